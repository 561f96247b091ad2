// A runaway PC: on the first reading above 600 it calls through a function pointer it never
// set to a function (0xFFFF, past the 32 KB of flash, as an erased table entry reads).
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
typedef void (*handler_t)(void);
volatile uint16_t table_entry = 0xFFFF;

void setup() {
  digitalWrite(RESET_N, HIGH);
  pinMode(RESET_N, OUTPUT);
  digitalWrite(CMD1, HIGH);
  digitalWrite(CMD2, HIGH);
  pinMode(CMD1, OUTPUT);
  pinMode(CMD2, OUTPUT);
}

void loop() {
  if (analogRead(A0) > 600) {
    handler_t h = (handler_t)table_entry;
    h();
  }
}
