// Native test runner: every suite, the golden vectors from the directory given as argument.
#include <stdio.h>

#include "check.h"
#include "suites.h"

void check_out_text(const char* text) { fputs(text, stdout); }

void check_out(const char* s) { fputs(s, stdout); }

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s VECTORS_DIR\n", argv[0]);
    return 2;
  }
  suite_crc();
  suite_cobs();
  suite_link();
  suite_table();
  suite_device();
  suite_player();
  suite_store();
  suite_store_writes();
  suite_next_frame();
  suite_vectors(argv[1]);
  if (check_failures()) {
    printf("FAIL: %lu of %lu checks failed\n", (unsigned long)check_failures(), (unsigned long)check_count());
    return 1;
  }
  printf("PASS: %lu checks\n", (unsigned long)check_count());
  return 0;
}
