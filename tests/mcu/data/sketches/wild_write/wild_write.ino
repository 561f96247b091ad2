// A wild pointer: above code 600 it stores a byte far past the 2 KiB of SRAM (0x0100-0x08FF),
// where no memory is. On the chip the write goes nowhere; simavr flags a crash.
volatile uint8_t *const wild = (volatile uint8_t *)0xF00D;

void setup() {
  digitalWrite(7, HIGH);
  pinMode(7, OUTPUT);
  digitalWrite(5, HIGH);
  digitalWrite(6, HIGH);
  pinMode(5, OUTPUT);
  pinMode(6, OUTPUT);
}

void loop() {
  if (analogRead(A0) > 600) *wild = 0x5A;
}
