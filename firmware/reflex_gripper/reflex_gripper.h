/*
 * reflex_gripper.h — pin map, settings record and fixed constants of the sketch.
 * Board figures (threshold, drive, timing, temperature table) live in reflex_config.h.
 */
#ifndef REFLEX_GRIPPER_H
#define REFLEX_GRIPPER_H

#include <Arduino.h>

#define RG_VERSION "1.0.0"
#define RG_BAUD RG_UART_BAUD  // mcu.uart_baud (reflex_config.h)
#define RG_PROTOCOL 1  // PROTOCOL.md version

// Pin map (see the sketch header): the [mcu] table, generated into reflex_config.h.
#define PIN_THERMISTOR RG_PIN_THERMISTOR  // A0 (ADC0): thermistor divider
#define PIN_Q_SENSE RG_PIN_Q_SENSE        // D2 (INT0): 555 output Q
#define PIN_RELEASE_SENSE RG_PIN_RELEASE_SENSE  // D4: release sensor (high: object clear)
#define PIN_CMD1 RG_PIN_CMD1              // D5 (OC0B): H-bridge IN1 command
#define PIN_CMD2 RG_PIN_CMD2              // D6 (OC0A): H-bridge IN2 command (PWM)
#define PIN_RESET_N RG_PIN_RESET_N        // D7: 555 RESET, active low

// Drive modes of the H-bridge commands.
#define DRIVE_COAST 0
#define DRIVE_HOLD 1
#define DRIVE_OPEN 2
#define DRIVE_CLOSE 3  // reverse (01) for close_ms after GRIP, then hold

// Serial protocol (PROTOCOL.md): bounded input line, telemetry limits, error codes.
#define RX_LINE_MAX 64           // bytes of one host line, checksum included (CR LF not)
#define TX_T_LINE_MAX 48         // longest telemetry line: sent only if this much TX room
#define STREAM_MAX_HZ 1000
#define RG_CLOSE_MS_DEFAULT 300  // GRIP: drive closed this long, then hold (brake)
#define ERR_CHECKSUM 1
#define ERR_TOO_LONG 2
#define ERR_UNKNOWN 3
#define ERR_USAGE 4
#define ERR_RANGE 5
#define ERR_BUSY 6
#define ERR_BYTE 7               // a byte outside printable ASCII (NUL, control, >= 0x7F)

// Ranges of the settings (PROTOCOL.md "Keys"); each fits the type that holds it (checked by
// static_assert in the sketch). reflexsim.params.FIRMWARE_LIMITS mirrors these numbers.
#define RG_THRESHOLD_MIN_CX100 (-4000)  // int16_t
#define RG_THRESHOLD_MAX_CX100 15000
#define RG_HYSTERESIS_MIN_CX100 0       // int16_t
#define RG_HYSTERESIS_MAX_CX100 5000
#define RG_OPEN_MS_MIN 1                // uint16_t
#define RG_OPEN_MS_MAX 60000
#define RG_CLOSE_MS_MIN 0               // uint16_t
#define RG_CLOSE_MS_MAX 60000
#define RG_AVERAGING_MIN 1              // uint16_t sum of 10-bit codes
#define RG_AVERAGING_MAX 64

// Persistent settings (EEPROM address 0). config_id ties a record to the board figures the
// firmware was built from; checksum must stay the last byte.
#define SETTINGS_ADDR 0
#define SETTINGS_MAGIC 0x5247u  // "RG"
struct Settings {
  uint16_t magic;
  uint16_t config_id;
  int16_t threshold_cx100;   // hot threshold, 0.01 degC
  int16_t hysteresis_cx100;  // hysteresis, 0.01 K
  uint8_t pwm_value;         // analogWrite value on IN2 while opening
  uint16_t open_ms;          // how long to drive open
  uint8_t checksum;
};

#endif
