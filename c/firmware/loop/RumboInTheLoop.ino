/*
 * RumboInTheLoop: the seed's board (CKDevices Mongoose, ATmega328P) calibrating itself,
 * firmware in the loop. Instead of an ADXL345 and an HMC5883L it reads a recorded sweep
 * compiled into flash (RumboLoopSamples.h, written by c/firmware/firmware.py from
 * src/rumbo/data/montevideo_sweep.csv), 50 times a second, and prints the Mongoose
 * firmware's lines (Output.pde, every PRINT_* switch on but the barometer's):
 *
 *     !ANG:,roll,pitch,yaw,SEN:,ax,ay,az,gx,gy,gz,mx,my,mz,heading,temperature,pressure,RAW:,ax,ay,az,gx,gy,gz,mx,my,mz
 *
 * RAW: the sensor registers (what rumbo fits); SEN: the sensors as the firmware corrects
 * them (the magnetometer less the board's own hard-iron offset, the accelerometer negated
 * as the DCM's gravity) and the tilt-compensated heading (radians) of the calibrated
 * field; ANG: roll and pitch from the accelerometer, that heading as yaw (degrees).
 * Every sample also joins the online calibrator; once the coverage passes 0.65 and at the
 * end the board solves and applies its new calibration, printed as a "#RUMBO CALIBRATION"
 * line (rumbo's mongoose reader skips and counts it). Then "#RUMBO LOOP" gives the busy
 * time (calibrator, apply and heading; the whole loop with the printing) and the RAM
 * (static, and never touched by the stack: painted at start-up) and the board stops.
 * c/firmware/firmware.py runs it in simavr and checks the board's calibration against
 * "rumbo fit" on the lines it printed.
 */

#include <avr/interrupt.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>
#include <string.h>

#include "Rumbo.h"
#include "RumboLoopSamples.h"  // RUMBO_LOOP_SAMPLES rows of {mx, my, mz, ax, ay, az} in counts, PROGMEM

static RumboOnlineCalibrator calibrator;
static RumboCalibration calibration = {{0.0f, 0.0f, 0.0f}, {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}};
static bool solvedOnce = false;
static unsigned long calibratorMicros = 0;  // AddSample + apply + heading, all samples
static unsigned long loopMicros = 0;        // the whole loop body, printing included

extern uint8_t _end;  // the linker's end of .data and .bss: the stack grows down towards it

static void paintStack(void) {  // fills the free RAM with a pattern; freeStack finds how much stayed untouched
  uint8_t *const top = (uint8_t *) SP - 16;
  for (uint8_t *byte = &_end; byte < top; byte++) {
    *byte = 0xA5;
  }
}

static unsigned int freeStack(void) {
  const uint8_t *byte = &_end;
  while ((byte < (const uint8_t *) RAMEND) && (*byte == 0xA5)) {
    byte++;
  }
  return (unsigned int) (byte - &_end);
}

static void printHex(float value) {  // the float's bits, exactly (Print rounds to a few digits)
  uint32_t bits;
  memcpy(&bits, &value, sizeof(bits));
  Serial.print(' ');
  Serial.print(bits, HEX);
}

static void printCalibration(void) {  // samples, then b and K (row-major) as IEEE-754 single hex
  Serial.print(F("#RUMBO CALIBRATION "));
  Serial.print(RumboOnlineCalibratorSampleCount(&calibrator));
  for (int i = 0; i < 3; i++) {
    printHex(calibration.hardIronOffset[i]);
  }
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      printHex(calibration.softIronMatrix[i][j]);
    }
  }
  Serial.println();
}

static void solve(void) {
  RumboCalibration fitted;
  const RumboResult result = RumboOnlineCalibratorSolve(&calibrator, 1.0f, &fitted);
  if (result == RumboResultOk) {
    calibration = fitted;
    solvedOnce = true;
    printCalibration();
  } else {
    Serial.print(F("#RUMBO SOLVE FAILED "));
    Serial.println((int) result);
  }
}

static void printWords(const float *values, int count, int digits) {
  for (int i = 0; i < count; i++) {
    Serial.print(',');
    Serial.print(values[i], digits);
  }
}

void setup() {
  paintStack();
  Serial.begin(115200);
  const RumboVector zero = {{0.0f, 0.0f, 0.0f}};
  RumboOnlineCalibratorInitialise(&calibrator, zero);
}

void loop() {
  static unsigned long next = 0;
  static unsigned int index = 0;
  if (index == RUMBO_LOOP_SAMPLES) {
    solve();
    Serial.print(F("#RUMBO LOOP samples "));
    Serial.print(index);
    Serial.print(F(" calibrator_us "));
    Serial.print(calibratorMicros);
    Serial.print(F(" loop_us "));
    Serial.print(loopMicros);
    Serial.print(F(" elapsed_us "));
    Serial.print(micros());
    Serial.print(F(" static_ram "));
    Serial.print((unsigned int) (&_end - (uint8_t *) RAMSTART));
    Serial.print(F(" never_used_ram "));
    Serial.println(freeStack());
    Serial.flush();
    cli();  // simavr ends the run when the core sleeps with interrupts off
    sleep_enable();
    sleep_cpu();
  }
  if ((long) (millis() - next) < 0) {
    return;
  }
  next += 20;  // 50 Hz
  const unsigned long start = micros();
  int16_t words[6];
  for (int i = 0; i < 6; i++) {
    words[i] = (int16_t) pgm_read_word(&rumboLoopSamples[index][i]);
  }
  index++;
  const RumboVector raw = {{(float) words[0], (float) words[1], (float) words[2]}};
  const RumboVector accelerometer = {{(float) words[3], (float) words[4], (float) words[5]}};
  (void) RumboOnlineCalibratorAddSample(&calibrator, raw);
  RumboVector calibrated = {{0.0f, 0.0f, 0.0f}};
  float heading = 0.0f;
  (void) RumboCalibrationApply(&calibration, raw, &calibrated);
  (void) RumboHeadingTiltCompensated(accelerometer, calibrated, RumboFrameNed, &heading);
  calibratorMicros += micros() - start;

  const float roll = atan2(-accelerometer.axis.y, -accelerometer.axis.z) * (180.0f / (float) M_PI);
  const float pitch = atan2(accelerometer.axis.x, sqrt(accelerometer.axis.y * accelerometer.axis.y + accelerometer.axis.z * accelerometer.axis.z)) * (180.0f / (float) M_PI);
  const float angles[3] = {roll, pitch, heading};
  const float sensors[12] = {-accelerometer.axis.x, -accelerometer.axis.y, -accelerometer.axis.z, 0.0f, 0.0f, 0.0f,
                             raw.axis.x - calibration.hardIronOffset[0], raw.axis.y - calibration.hardIronOffset[1], raw.axis.z - calibration.hardIronOffset[2],
                             heading * ((float) M_PI / 180.0f), 0.0f, 0.0f};
  Serial.print(F("!ANG:"));
  printWords(angles, 3, 2);
  Serial.print(F(",SEN:"));
  printWords(sensors, 9, 2);
  printWords(&sensors[9], 1, 4);
  printWords(&sensors[10], 2, 0);
  Serial.print(F(",RAW:"));
  for (int i = 0; i < 9; i++) {
    Serial.print(',');
    Serial.print((i < 3) ? words[3 + i] : ((i < 6) ? 0 : words[i - 6]));
  }
  Serial.println();
  if (!solvedOnce && RumboOnlineCalibratorCoverageFraction(&calibrator) > 0.65f) {
    solve();
  }
  loopMicros += micros() - start;
}
