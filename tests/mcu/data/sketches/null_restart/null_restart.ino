// A call through a null function pointer on the first reading above 600: the PC jumps to
// the reset vector, which is not a reset (the IO registers keep their values): the C
// start-up code and setup() run again, print "boot" and read again, so from then on the
// sketch restarts after every reading. Its pins stay driven (brake, RESET high).
const int CMD1 = 5, CMD2 = 6, RESET_N = 7;
typedef void (*handler_t)(void);
volatile uint16_t table_entry = 0;

void setup() {
  Serial.begin(115200);
  Serial.println("boot");
  Serial.flush();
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
