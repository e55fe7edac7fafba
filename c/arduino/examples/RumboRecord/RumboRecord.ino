/*
 * RumboRecord: prints the seed firmware's lines (the CKDevices Mongoose's Output.pde),
 *
 *     !ANG:roll,pitch,yaw,RAW:,ax,ay,az,gx,gy,gz,mx,my,mz
 *
 * from an ADXL345 accelerometer and an HMC5883L magnetometer, 50 times a second, for
 * "rumbo record" (or a serial capture read by "rumbo fit"). This sketch has no attitude
 * filter and no gyroscope: ANG and the gyroscope words are 0 (rumbo keeps ANG as the
 * board's own attitude and fits on the raw words). Turn the board through every direction
 * while recording; then "rumbo fit" and "rumbo export --format c-header" for RumboHeading.
 */

#include <Wire.h>

const uint8_t magnetometerAddress = 0x1E;   // HMC5883L
const uint8_t accelerometerAddress = 0x53;  // ADXL345

static void writeRegister(uint8_t address, uint8_t reg, uint8_t value) {
  Wire.beginTransmission(address);
  Wire.write(reg);
  Wire.write(value);
  Wire.endTransmission();
}

static bool readWords(uint8_t address, uint8_t reg, bool bigEndian, int16_t words[3]) {
  Wire.beginTransmission(address);
  Wire.write(reg);
  if (Wire.endTransmission() != 0 || Wire.requestFrom(address, (uint8_t) 6) != 6) {
    return false;
  }
  for (int i = 0; i < 3; i++) {
    uint8_t first = Wire.read();
    uint8_t second = Wire.read();
    words[i] = bigEndian ? (int16_t) ((first << 8) | second) : (int16_t) ((second << 8) | first);
  }
  return true;
}

void setup() {
  Serial.begin(115200);
  Wire.begin();
  writeRegister(magnetometerAddress, 0x00, 0x18);    // 75 Hz
  writeRegister(magnetometerAddress, 0x02, 0x00);    // continuous measurement
  writeRegister(accelerometerAddress, 0x31, 0x08);   // full resolution
  writeRegister(accelerometerAddress, 0x2D, 0x08);   // measure
}

void loop() {
  static unsigned long next = 0;
  int16_t accelerometer[3], magnetometer[3];  // magnetometer registers X, Z, Y
  if ((long) (millis() - next) < 0) {
    return;
  }
  next += 20;
  if (!readWords(accelerometerAddress, 0x32, false, accelerometer) || !readWords(magnetometerAddress, 0x03, true, magnetometer)) {
    return;
  }
  Serial.print("!ANG:0.00,0.00,0.00,RAW:");
  const int16_t words[9] = {accelerometer[0], accelerometer[1], accelerometer[2], 0, 0, 0, magnetometer[0], magnetometer[2], magnetometer[1]};
  for (int i = 0; i < 9; i++) {
    Serial.print(',');
    Serial.print(words[i]);
  }
  Serial.println();
}
