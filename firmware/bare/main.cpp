// Entry point of the bare (no Arduino core) build: what the Arduino core's main() would do.
void setup();
void loop();

int main() {
  setup();
  for (;;) loop();
}
