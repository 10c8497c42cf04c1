// A public MPU-6050 driver reading snail-emu's virtual part: johnny-five's IMU (controller "MPU6050") over
// firmata-io and serialport, talking to StandardFirmata in the emulator through its pty. None of that code is
// ours: npm installs it (package-lock.json); this script only wires it up and prints what the driver reports.
//
// usage: node read_mpu6050.js PTY_PATH
//
// stdout, one JSON object a line:
//   {"open": true}                                 the port is open (the emulator may start running)
//   {"ready": {"firmware": ..., "version": ...}}   Firmata's handshake is done and the IMU is created
//   {"rx": N, "readings": K, "raw": {...}, "g": {...}, "celsius": C}
//        after every chunk of bytes the port delivers, once the driver has handled it: N bytes received in
//        all, K readings the driver has decoded, the last reading's raw accelerometer counts (the driver's
//        int16 of the 14 bytes from ACCEL_XOUT_H), and what johnny-five's Accelerometer and Thermometer report
//        (g, degrees C; null before the first reading)
//   {"error": "..."}                               then the process exits with status 1
// Time is the emulator's: nothing here waits on a clock; the host steps the emulator and reads these lines.
"use strict";

const { SerialPort } = require("serialport");
const Firmata = require("firmata-io").Firmata;
const five = require("johnny-five");

const HANG_GUARD_MS = 600000;   // the connect and version timeouts of johnny-five and firmata: the host guards

function say(object) {
  process.stdout.write(JSON.stringify(object) + "\n");
}

function fail(message) {
  say({ error: String(message) });
  process.exit(1);
}

const path = process.argv[2];
if (!path || process.argv.length !== 3) {
  fail("usage: node read_mpu6050.js PTY_PATH (the pty snail-emu printed)");
}

const transport = new SerialPort({ path, baudRate: 57600 }, error => error && fail(
  `cannot open ${path}: ${error.message.replace(/^Error: /, "").replace(/, cannot open .*$/, "")}`));
const io = new Firmata(transport, { reportVersionTimeout: HANG_GUARD_MS });
const board = new five.Board({ io, repl: false, debug: false, sigint: false, timeout: HANG_GUARD_MS });
board.on("error", error => fail(error.message || error));
transport.on("open", () => say({ open: true }));
transport.on("close", () => process.exit(0));

let rx = 0;
let readings = 0;
let raw = null;
let imu = null;

board.on("ready", () => {
  imu = new five.IMU({ controller: "MPU6050", board });
  // The driver johnny-five's components share (one per board and address): its decoded reading.
  five.IMU.Drivers.get(board, "MPU6050", { address: 0x68 }).on("data", ({ accelerometer }) => {
    readings++;
    raw = { x: accelerometer.x, y: accelerometer.y, z: accelerometer.z };
  });
  say({ ready: { firmware: io.firmware.name, version: io.firmware.version } });
});

// Registered after firmata-io's own listener: by now it has parsed this chunk and the driver has handled it.
transport.on("data", chunk => {
  rx += chunk.length;
  const line = { rx, readings, raw, g: null, celsius: null };
  if (imu && readings > 0) {
    line.g = { x: imu.accelerometer.x, y: imu.accelerometer.y, z: imu.accelerometer.z };
    line.celsius = imu.thermometer.celsius;
  }
  say(line);
});

process.stdin.on("end", () => transport.close());
process.stdin.resume();
