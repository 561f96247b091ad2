/*
 * open_when_hot — the smallest brain the reflexsim board can race: open the gripper as soon
 * as one analogRead of the thermistor divider exceeds THRESHOLD_CODE.
 *
 * It differs from the project's sketch on purpose: other pins (declared to reflexsim in the
 * [mcu] table of board.toml beside this file), a .ino not named like its folder, no serial
 * protocol, no averaging, no timer: analogRead in a tight loop (one conversion is 13 ADC
 * clocks = 104 us at 125 kHz), so it opens at most one conversion after the divider crosses
 * (THRESHOLD_CODE + 1) * 5 V / 1024, plus the 11.5 ADC clocks from sample-and-hold to result.
 */

#define PIN_CMD1 9       // H-bridge IN1
#define PIN_CMD2 10      // H-bridge IN2
#define PIN_RESET_N 8    // 555 RESET, held high (the reflex stays armed)
#define PIN_Q_SENSE 3    // 555 output Q (read, unused)
#define PIN_DIVIDER A1   // thermistor divider (rises with temperature)
#define THRESHOLD_CODE 700  // about 43.5 degC with the default divider

static bool opened = false;

void setup() {
  digitalWrite(PIN_RESET_N, HIGH);
  pinMode(PIN_RESET_N, OUTPUT);
  digitalWrite(PIN_CMD1, HIGH);  // IN1 IN2 = 11: brake, holding the object
  digitalWrite(PIN_CMD2, HIGH);
  pinMode(PIN_CMD1, OUTPUT);
  pinMode(PIN_CMD2, OUTPUT);
  pinMode(PIN_Q_SENSE, INPUT);
}

void loop() {
  if (!opened && analogRead(PIN_DIVIDER) > THRESHOLD_CODE) {
    digitalWrite(PIN_CMD2, LOW);  // IN1 IN2 = 10: forward, the gripper opens
    opened = true;
  }
}
