// The golden vectors of protocol/vectors (written by the Python host) checked against the firmware.
#include <stdio.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "check.h"
#include "cobs.h"
#include "crc.h"
#include "fixture.h"
#include "store.h"
#include "suites.h"

namespace {

typedef std::vector<uint8_t> Bytes;

struct Record {
  std::string kind;
  std::map<std::string, std::string> fields;
  std::string where;  // file:line
};

struct Frame {
  uint8_t seq;
  uint8_t msg;
  Bytes payload;
};

void say(const std::string& s) { check_out(s.c_str()); }

bool load(const std::string& path, std::vector<Record>* out) {
  std::ifstream in(path.c_str());
  if (!in) return false;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    number++;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    Record r;
    words >> r.kind;
    if (r.kind.empty()) continue;
    r.where = path + ":" + std::to_string(number);
    std::string word;
    while (words >> word) {
      size_t eq = word.find('=');
      if (eq != std::string::npos) r.fields[word.substr(0, eq)] = word.substr(eq + 1);
    }
    out->push_back(r);
  }
  return true;
}

bool need(const Record& r, const char* key) {
  if (r.fields.count(key)) return true;
  say("FAIL " + r.where + ": no field " + key + "\n");
  CHECK(false);
  return false;
}

Bytes hex(const std::string& s) {
  Bytes b;
  for (size_t i = 0; i + 1 < s.size(); i += 2) b.push_back((uint8_t)std::stoul(s.substr(i, 2), 0, 16));
  return b;
}

std::vector<long> list(const std::string& s) {
  std::vector<long> v;
  std::istringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) v.push_back(std::stol(item));
  }
  return v;
}

unsigned long number(const Record& r, const char* key, int base) {
  return std::stoul(r.fields.at(key), 0, base);
}

bool expect(bool ok, const Record& r, const std::string& what) {
  if (!CHECK(ok)) say("  at " + r.where + " (" + r.kind + "): " + what + "\n");
  return ok;
}

// Feeds wire bytes to a fresh receiver and collects the frames it accepts.
std::vector<Frame> receive(const Bytes& wire, Link* link) {
  std::vector<Frame> frames;
  link_init(link);
  for (uint8_t b : wire) {
    if (link_rx_byte(link, b) != LINK_FRAME) continue;
    uint8_t len;
    const uint8_t* p = link_payload(link, &len);
    frames.push_back(Frame{link_seq(link), link_msg(link), Bytes(p, p + len)});
  }
  return frames;
}

// An EEPROM image in a vector that logs the writes an update makes (bytes holding the value skipped).
struct LoggedEeprom {
  Bytes cells = Bytes(SNAIL_EEPROM_SIZE, 0xFF);
  std::string writes;  // "addr:hh,..." as in frames.vec
};

uint8_t logged_read(void* ctx, uint16_t addr) { return ((LoggedEeprom*)ctx)->cells.at(addr); }

void logged_update(void* ctx, uint16_t addr, uint8_t value) {
  LoggedEeprom* ee = (LoggedEeprom*)ctx;
  if (ee->cells.at(addr) == value) return;
  ee->cells[addr] = value;
  char item[16];
  snprintf(item, sizeof item, "%s%u:%02x", ee->writes.empty() ? "" : ",", addr, value);
  ee->writes += item;
}

// SAVE of an `eeprom` record's table into ee with its autorun and cycles; returns the status.
uint8_t save_record(const Record& r, LoggedEeprom* ee) {
  Eeprom io = {logged_read, logged_update, ee};
  Bytes table = hex(r.fields.at("table"));
  uint32_t readback = 0;
  uint32_t crc = crc32(table.data(), (uint16_t)table.size());
  uint8_t st = store_save(&io, table.data(), (uint16_t)table.size(), crc, (uint8_t)number(r, "autorun", 10),
                          (uint32_t)number(r, "cycles", 10), 0, &readback);
  expect(st == SNAIL_ST_OK && readback == crc, r, "store_save");
  return st;
}

// The record bytes, SAVE's and FORGET's writes in order, and what power-up makes of an image.
void eeprom_records(const std::vector<Record>& records) {
  std::map<std::string, Record> saved;
  std::map<std::string, int> seen;
  for (const Record& r : records) {
    if (r.kind.compare(0, 6, "eeprom") != 0) continue;
    seen[r.kind]++;
    if (r.kind == "eeprom" && need(r, "name") && need(r, "table") && need(r, "record")) {
      LoggedEeprom ee;
      save_record(r, &ee);
      expect(Bytes(ee.cells.begin(), ee.cells.begin() + SNAIL_EEPROM_RECORD_SIZE) == hex(r.fields.at("record")),
             r, "record bytes");
      saved[r.fields.at("name")] = r;
    } else if ((r.kind == "eeprom_save" || r.kind == "eeprom_forget") && need(r, "from") && need(r, "writes")) {
      LoggedEeprom ee;
      const std::string& from = r.fields.at("from");
      if (from != "erased") {
        if (!expect(saved.count(from) > 0, r, "unknown record " + from)) continue;
        save_record(saved[from], &ee);
      }
      ee.writes.clear();
      if (r.kind == "eeprom_forget") {
        Eeprom io = {logged_read, logged_update, &ee};
        store_forget(&io);
      } else if (need(r, "to") && expect(saved.count(r.fields.at("to")) > 0, r, "unknown record")) {
        save_record(saved[r.fields.at("to")], &ee);
      }
      expect(ee.writes == r.fields.at("writes"), r, "writes " + ee.writes);
    } else if (r.kind == "eeprom_boot" && need(r, "image") && need(r, "boot") && need(r, "saved_crc32")) {
      LoggedEeprom ee;
      Bytes image = hex(r.fields.at("image"));
      std::copy(image.begin(), image.end(), ee.cells.begin());
      Eeprom io = {logged_read, logged_update, &ee};
      fx_reset();
      device_boot(&fx_device, &io, 0);
      uint8_t boot = fx_device.boot;
      expect(boot == number(r, "boot", 10), r, "boot " + std::to_string(boot));
      expect(fx_device.saved_crc32 == number(r, "saved_crc32", 16), r, "saved_crc32");
      expect(fx_device.saved_autorun == number(r, "autorun", 10), r, "autorun");
      bool loaded = boot == SNAIL_BOOT_LOADED || boot == SNAIL_BOOT_AUTORUN;
      expect(loaded == (table_in_use(&fx_device.tables) != 0), r, "table in use");
      if (boot == SNAIL_BOOT_AUTORUN) {
        expect(fx_device.player.cycles_goal == number(r, "cycles", 10), r, "autorun cycles");
      }
      expect(ee.writes.empty(), r, "power-up writes nothing");
    }
  }
  const char* kinds[] = {"eeprom", "eeprom_save", "eeprom_forget", "eeprom_boot"};
  for (const char* k : kinds) {
    if (!CHECK(seen[k] > 0)) say(std::string("  frames.vec has no ") + k + " record\n");
  }
}

void frame_records(const std::vector<Record>& records) {
  std::map<std::string, Frame> named;
  std::map<std::string, int> seen;
  static Link link;
  for (const Record& r : records) {
    seen[r.kind]++;
    if (r.kind == "crc16" && need(r, "data") && need(r, "value")) {
      Bytes d = hex(r.fields.at("data"));
      expect(crc16(d.data(), (uint16_t)d.size()) == number(r, "value", 16), r, "crc16");
    } else if (r.kind == "crc32" && need(r, "data") && need(r, "value")) {
      Bytes d = hex(r.fields.at("data"));
      expect(crc32(d.data(), (uint16_t)d.size()) == number(r, "value", 16), r, "crc32");
    } else if (r.kind == "cobs" && need(r, "raw") && need(r, "enc")) {
      Bytes raw = hex(r.fields.at("raw"));
      Bytes enc = hex(r.fields.at("enc"));
      Bytes out(raw.size() + 2);
      uint8_t n = cobs_encode(raw.data(), (uint8_t)raw.size(), out.data());
      expect(Bytes(out.begin(), out.begin() + n) == enc, r, "cobs_encode");
      Bytes back(enc.size() + 1);
      int16_t m = cobs_decode(enc.data(), (uint8_t)enc.size(), back.data());
      expect(m == (int16_t)raw.size() && Bytes(back.begin(), back.begin() + m) == raw, r, "cobs_decode");
    } else if (r.kind == "frame" && need(r, "name") && need(r, "seq") && need(r, "msg") &&
               need(r, "payload") && need(r, "wire")) {
      Frame f{(uint8_t)number(r, "seq", 10), (uint8_t)number(r, "msg", 10), hex(r.fields.at("payload"))};
      Bytes wire = hex(r.fields.at("wire"));
      uint8_t out[SNAIL_FRAME_WIRE_MAX];
      uint8_t n = link_encode(f.seq, f.msg, f.payload.data(), (uint8_t)f.payload.size(), out);
      expect(Bytes(out, out + n) == wire, r, "link_encode gives wire");
      std::vector<Frame> got = receive(wire, &link);
      expect(got.size() == 1 && got[0].seq == f.seq && got[0].msg == f.msg &&
                 got[0].payload == f.payload, r, "the receiver decodes wire");
      named[r.fields.at("name")] = f;
    } else if (r.kind == "stream" && need(r, "wire") && need(r, "frames") && need(r, "crc_errors") &&
               need(r, "resyncs")) {
      std::vector<Frame> got = receive(hex(r.fields.at("wire")), &link);
      std::istringstream names(r.fields.at("frames"));
      std::string name;
      size_t i = 0;
      bool same = true;
      while (std::getline(names, name, ',')) {
        if (name.empty()) continue;
        if (!named.count(name)) {
          expect(false, r, "unknown frame " + name);
          same = false;
          continue;
        }
        const Frame& f = named[name];
        same = same && i < got.size() && got[i].seq == f.seq && got[i].msg == f.msg &&
               got[i].payload == f.payload;
        i++;
      }
      expect(same && i == got.size(), r, "decoded frames (" + std::to_string(got.size()) + ")");
      expect(link.counters.crc_errors == number(r, "crc_errors", 10), r,
             "crc_errors " + std::to_string(link.counters.crc_errors));
      expect(link.counters.resyncs == number(r, "resyncs", 10), r,
             "resyncs " + std::to_string(link.counters.resyncs));
    }
  }
  const char* kinds[] = {"crc16", "crc32", "cobs", "frame", "stream"};
  for (const char* k : kinds) {
    if (!CHECK(seen[k] > 0)) say(std::string("  frames.vec has no ") + k + " record\n");
  }
}

void run_record(const Record& r, const std::map<std::string, Record>& tables) {
  const std::string& table_name = r.fields.at("table");
  if (!expect(tables.count(table_name) > 0, r, "unknown table " + table_name)) return;
  const Record& t = tables.at(table_name);
  Bytes bytes = hex(t.fields.at("bytes"));
  uint32_t want_crc = (uint32_t)number(t, "crc32", 16);
  fx_reset();
  const std::string& from = r.fields.at("from");
  if (from != "home") {
    std::vector<long> held = list(from);
    if (!expect(held.size() == 2, r, "from")) return;
    expect(fx_hold_at((uint16_t)held[0], (uint16_t)held[1]) == SNAIL_ST_OK, r, "hold at from");
  }
  TableSource src = fx_bytes_source(bytes.data(), (uint16_t)bytes.size());
  uint16_t chunks = 0;
  uint8_t st = fx_begin(&src, want_crc, &chunks);
  for (uint16_t i = 0; st == SNAIL_ST_OK && i < chunks; i++) st = fx_chunk(&src, i);
  uint32_t got_crc = 0;
  if (st == SNAIL_ST_OK) st = fx_commit(&got_crc);
  if (!expect(st == SNAIL_ST_OK, r, "upload status " + std::to_string(st))) return;
  expect(got_crc == want_crc, r, "COMMIT reports the table's crc32");
  if (!expect(fx_start((uint32_t)number(r, "cycles", 10)) == SNAIL_ST_OK, r, "START")) return;
  unsigned long frames = number(r, "frames", 10);
  std::vector<long> ch0 = list(r.fields.at("ch0"));
  std::vector<long> ch1 = list(r.fields.at("ch1"));
  if (!expect(ch0.size() == frames && ch1.size() == frames, r, "list lengths")) return;
  for (unsigned long k = 0; k < frames; k++) {
    uint16_t out[2];
    fx_tick(out);
    if (!expect(out[0] == ch0[k] && out[1] == ch1[k], r,
                "frame " + std::to_string(k) + ": " + std::to_string(out[0]) + "," +
                    std::to_string(out[1]) + " want " + std::to_string(ch0[k]) + "," +
                    std::to_string(ch1[k]))) {
      return;
    }
  }
  expect(fx_device.player.state == number(r, "state", 10), r, "final state");
}

// LIVE(step, delay, slew) through the dispatcher: the status.
uint8_t send_live(uint32_t step, uint32_t delay, uint32_t slew) {
  uint8_t payload[SNAIL_LIVE_REQ_SIZE];
  le_put_u32(payload + SNAIL_LIVE_REQ_STEP, step);
  le_put_u32(payload + SNAIL_LIVE_REQ_DELAY, delay);
  le_put_u32(payload + SNAIL_LIVE_REQ_SLEW, slew);
  uint8_t body[LINK_REPLY_BODY_MAX];
  return fx_request(SNAIL_MSG_LIVE, payload, SNAIL_LIVE_REQ_SIZE, body) >= 1 ? body[0] : 0xFF;
}

// A live record: upload from power-up, the changes at 0 before START (endless), the others before their frame.
void live_record(const Record& r, const std::map<std::string, Record>& tables) {
  const std::string& table_name = r.fields.at("table");
  if (!expect(tables.count(table_name) > 0, r, "unknown table " + table_name)) return;
  Bytes bytes = hex(tables.at(table_name).fields.at("bytes"));
  fx_reset();
  TableSource src = fx_bytes_source(bytes.data(), (uint16_t)bytes.size());
  if (!expect(fx_upload(&src) == SNAIL_ST_OK, r, "upload")) return;
  std::vector<std::vector<unsigned long>> changes;
  std::string text = r.fields.at("changes");
  size_t at = 0;
  while (at <= text.size()) {
    size_t end = text.find(',', at);
    std::string one = text.substr(at, end == std::string::npos ? std::string::npos : end - at);
    std::vector<unsigned long> fields;
    size_t from = 0;
    while (from <= one.size()) {
      size_t colon = one.find(':', from);
      fields.push_back(std::stoul(one.substr(from, colon == std::string::npos ? std::string::npos : colon - from)));
      if (colon == std::string::npos) break;
      from = colon + 1;
    }
    if (!expect(fields.size() == 4, r, "a change is at:step:delay:slew")) return;
    changes.push_back(fields);
    if (end == std::string::npos) break;
    at = end + 1;
  }
  size_t next = 0;
  for (; next < changes.size() && changes[next][0] == 0; next++) {
    expect(send_live(changes[next][1], changes[next][2], changes[next][3]) == SNAIL_ST_OK, r, "LIVE before START");
  }
  if (!expect(fx_start(0) == SNAIL_ST_OK, r, "START")) return;
  unsigned long frames = number(r, "frames", 10);
  std::vector<long> ch0 = list(r.fields.at("ch0"));
  std::vector<long> ch1 = list(r.fields.at("ch1"));
  if (!expect(ch0.size() == frames && ch1.size() == frames, r, "list lengths")) return;
  for (unsigned long k = 0; k < frames; k++) {
    for (; next < changes.size() && changes[next][0] == k; next++) {
      expect(send_live(changes[next][1], changes[next][2], changes[next][3]) == SNAIL_ST_OK, r, "LIVE");
    }
    uint16_t out[2];
    fx_tick(out);
    if (!expect(out[0] == ch0[k] && out[1] == ch1[k], r,
                "frame " + std::to_string(k) + ": " + std::to_string(out[0]) + "," +
                    std::to_string(out[1]) + " want " + std::to_string(ch0[k]) + "," +
                    std::to_string(ch1[k]))) {
      return;
    }
  }
  expect(fx_device.player.state == number(r, "state", 10), r, "final state");
}

// A refused record: hold at `from`, upload the table, START must answer `status` and keep holding.
void refused_record(const Record& r, const std::map<std::string, Record>& tables) {
  const std::string& table_name = r.fields.at("table");
  if (!expect(tables.count(table_name) > 0, r, "unknown table " + table_name)) return;
  Bytes bytes = hex(tables.at(table_name).fields.at("bytes"));
  fx_reset();
  std::vector<long> held = list(r.fields.at("from"));
  if (!expect(held.size() == 2, r, "from")) return;
  expect(fx_hold_at((uint16_t)held[0], (uint16_t)held[1]) == SNAIL_ST_OK, r, "hold at from");
  TableSource src = fx_bytes_source(bytes.data(), (uint16_t)bytes.size());
  if (!expect(fx_upload(&src) == SNAIL_ST_OK, r, "upload")) return;
  expect(fx_start(0) == number(r, "status", 10), r, "START status");
  uint16_t out[2];
  expect(fx_tick(out) == SNAIL_STATE_HOLD && out[0] == held[0] && out[1] == held[1], r, "still held");
}

void table_records(const std::vector<Record>& records) {
  std::map<std::string, Record> tables;
  int runs = 0, refusals = 0, lives = 0;
  for (const Record& r : records) {
    if (r.kind == "table" && need(r, "name") && need(r, "bytes") && need(r, "crc32")) {
      Bytes b = hex(r.fields.at("bytes"));
      expect(crc32(b.data(), (uint16_t)b.size()) == number(r, "crc32", 16), r, "crc32 of bytes");
      tables[r.fields.at("name")] = r;
    } else if (r.kind == "run" && need(r, "table") && need(r, "from") && need(r, "cycles") &&
               need(r, "frames") && need(r, "ch0") && need(r, "ch1") && need(r, "state")) {
      runs++;
      run_record(r, tables);
    } else if (r.kind == "live" && need(r, "table") && need(r, "changes") && need(r, "frames") && need(r, "ch0") &&
               need(r, "ch1") && need(r, "state")) {
      lives++;
      live_record(r, tables);
    } else if (r.kind == "refused" && need(r, "table") && need(r, "from") && need(r, "status")) {
      refusals++;
      refused_record(r, tables);
    }
  }
  if (!CHECK(!tables.empty() && runs > 0 && refusals > 0 && lives > 0)) {
    say("  tables.vec has no table, no run, no live or no refused record\n");
  }
}

}  // namespace

void suite_vectors(const char* dir) {
  check_suite(TEXT("vectors"));
  const char* files[] = {"frames.vec", "tables.vec"};
  for (const char* name : files) {
    std::string path = std::string(dir) + "/" + name;
    std::vector<Record> records;
    if (!CHECK(load(path, &records))) {
      say("  " + path + " is missing: the golden vectors come from the host (python -m snailctl.vectors)\n");
      continue;
    }
    say("  " + path + ": " + std::to_string(records.size()) + " records\n");
    if (std::string(name) == "frames.vec") {
      frame_records(records);
      eeprom_records(records);
    } else {
      table_records(records);
    }
  }
}
