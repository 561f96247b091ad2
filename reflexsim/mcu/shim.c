/*
 * reflexsim simavr shim: a small, deterministic C layer over libsimavr 1.6, built with cffi.
 *
 * It owns one avr_t, records what the firmware does with cycle stamps (pin changes, ADC
 * conversion starts, UART bytes) into flat buffers the host drains, and runs the core until a
 * cycle or until something the host asked to stop on happens. Nothing here waits for the wall
 * clock: the sleep callback is replaced and the UART's poll-sleep flag is cleared. In serve
 * mode (rs_serve) it raises ADC values at their sample instants from a host-given schedule
 * and stops only at the instants the schedule cannot decide.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <malloc.h>
#include <stdlib.h>
#include <string.h>

#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_io.h"
#include "sim_irq.h"
#include "avr_ioport.h"
#include "avr_adc.h"
#include "avr_uart.h"
#include "avr_eeprom.h"
#include "avr_extint.h"

#define RS_STOP_PIN 1u
#define RS_STOP_ADC 2u
#define RS_STOP_UART 4u
#define RS_STOP_FULL 8u
#define RS_STOP_DONE 16u
#define RS_STOP_SAMPLE 32u     /* an ADC conversion reached its sample-and-hold instant */

#define RS_NPORTS 3            /* B, C, D */
/* Host-given indices are checked before they index anything (a bad one is ignored). */
#define RS_PORT_OK(p) ((p) >= 0 && (p) < RS_NPORTS)
#define RS_PIN_OK(i) ((i) >= 0 && (i) < 8)
#define RS_PIN_CAP 8192
#define RS_ADC_CAP 256
#define RS_TX_CAP 16384
#define RS_RXQ_CAP 65536       /* storage; the usable depth is rx_limit (rs_uart_set_limit) */
#define RS_RXQ_DEFAULT 1024    /* host bytes waiting for the wire: ~0.1 s at 115200 Bd */
#define RS_LOG_CAP 4096
#define RS_SAMPLE_CAP 4096
#define RS_RESET_CAP 256

/* A pin change: its level, whether the host drove it (external), and whether the firmware
 * drives it (driven: DDR bit set); an undriven firmware pin is an input, high-impedance
 * (level 0) or pulled up (level 1, its PORT bit: INPUT_PULLUP). */
typedef struct rs_pin_event { uint64_t cycle; uint8_t port; uint8_t pin; uint8_t level; uint8_t external;
                              uint8_t driven; } rs_pin_event;
typedef struct rs_adc_event { uint64_t cycle; uint32_t kind; uint32_t src; uint32_t delay; } rs_adc_event;
typedef struct rs_tx_byte { uint64_t cycle; uint32_t byte; } rs_tx_byte;
/* A sample-and-hold instant in serve mode: served from the schedule (mV raised) or not. */
typedef struct rs_sample_event { uint64_t cycle; uint32_t mv; uint8_t channel; uint8_t served; } rs_sample_event;

typedef struct rs_sim rs_sim;
typedef struct rs_pin_ctx { rs_sim *sim; uint8_t port; uint8_t pin; uint8_t stop; uint8_t watched;
	avr_irq_t *irq; } rs_pin_ctx;

struct rs_sim {
	avr_t *avr;
	unsigned stop_mask, reason;
	rs_pin_ctx pins[RS_NPORTS][8];
	int8_t level[RS_NPORTS][8];
	int external;              /* non-zero while the host itself drives a pin */
	rs_pin_event pin_ev[RS_PIN_CAP]; unsigned n_pin;
	rs_adc_event adc_ev[RS_ADC_CAP]; unsigned n_adc;
	rs_tx_byte tx[RS_TX_CAP]; unsigned n_tx;
	uint8_t rxq[RS_RXQ_CAP]; unsigned rx_head, rx_tail;
	int xon;
	uint64_t rx_fed, xoff_count;
	unsigned rx_limit;         /* bytes the host queue holds; beyond it bytes are dropped */
	uint64_t rx_dropped;       /* host bytes dropped because the queue was full */
	avr_irq_t *uart_in;
	avr_irq_t *adc_base;
	unsigned lost;
	uint32_t sample_delay;     /* cycles from ADC_IRQ_OUT_TRIGGER to the sample-and-hold;
	                            * 0: 1.5 ADC clocks of the prescaler in ADCSRA */
	int sample_due;            /* a sample instant passed and its value is not raised yet */
	uint64_t n_samples;
	/* replay: ADC millivolts (one per sample, in order) and host pin changes fed from C */
	int replay;
	uint32_t *rp_mv; uint8_t *rp_ch; uint64_t n_rp_mv, i_rp_mv;
	uint64_t *rp_cycle; uint8_t *rp_port, *rp_pin, *rp_level; uint64_t n_rp_pin, i_rp_pin;
	/* serve mode: ADC values at sample instants from a host-given schedule of cycle
	 * intervals with a constant value, without stopping; other samples stop the run */
	int serve;
	int serve_channel;         /* the connected ADC input; others read 0 V */
	int sample_ch;             /* channel of the conversion whose sample is due */
	uint64_t sample_cycle;     /* its sample-and-hold cycle (start + sample_delay) */
	uint64_t *sc_lo, *sc_hi; uint32_t *sc_mv; uint64_t n_sc, i_sc;
	uint64_t sc_end;           /* samples at or after this cycle are the host's */
	int sc_refs;               /* ADMUX REFS the schedule's millivolts were computed for */
	rs_sample_event smp[RS_SAMPLE_CAP]; unsigned n_smp;
	/* MCU resets after the first (watchdog, a jump to the reset vector does not count):
	 * their cycles, noticed by an IO module of our own whose reset() simavr calls */
	avr_io_t reset_io;
	uint64_t resets[RS_RESET_CAP]; unsigned n_reset;
	uint8_t ddr_ever[RS_NPORTS];  /* DDR bits the firmware ever set (a reset clears DDR) */
	uint8_t host_driven[RS_NPORTS]; /* pins the host has driven (rs_set_pin): inputs */
	/* Direction of each firmware pin: its DDR and PORT bits as last written (a reset clears
	 * both), and whether the pin's last recorded change was driven (DDR set) or not. */
	uint8_t ddr[RS_NPORTS], portv[RS_NPORTS];
	uint8_t drove[RS_NPORTS];  /* DDR bits set since power-on or the last reset */
	int8_t driven[RS_NPORTS][8];
	struct rs_port_ctx { rs_sim *sim; uint8_t port; } port_ctx[RS_NPORTS];
	/* EEPROM accesses that would wait on the chip (within ee_twd cycles of a write) */
	uint64_t ee_write_cycle, ee_wait_n, ee_wait_first, ee_wait_last;
	uint32_t ee_twd;
	int ee_written;
	/* The cycle of each port's last PORT write (UINT64_MAX: none yet), and the pin raises it
	 * caused on outputs whose Timer0 compare output is connected, undone (rs_pin_notify) */
	uint64_t port_write_cycle[RS_NPORTS];
	uint8_t oc_pending[RS_NPORTS];  /* such pins to restore once the instruction is done */
	int oc_any;
	uint64_t oc_glitches;
	int restoring;
};

static char g_log[RS_LOG_CAP];
static unsigned g_log_len;

static void rs_logger(avr_t *avr, const int level, const char *fmt, va_list ap)
{
	(void)avr;
	if (level > LOG_WARNING || g_log_len >= RS_LOG_CAP - 1)
		return;
	int n = vsnprintf(g_log + g_log_len, RS_LOG_CAP - g_log_len, fmt, ap);
	if (n > 0)
		g_log_len += (unsigned)n < RS_LOG_CAP - g_log_len ? (unsigned)n : RS_LOG_CAP - 1 - g_log_len;
}

static void rs_no_sleep(avr_t *avr, avr_cycle_count_t how_long)
{
	(void)avr; (void)how_long;    /* simulated time only: never wait for the wall clock */
}

/* Record a change of pin c to (lvl, drv) unless it has that state already. */
static void rs_pin_record(rs_sim *s, rs_pin_ctx *c, int lvl, int drv)
{
	if (s->level[c->port][c->pin] == lvl && s->driven[c->port][c->pin] == drv)
		return;
	s->level[c->port][c->pin] = (int8_t)lvl;
	s->driven[c->port][c->pin] = (int8_t)drv;
	if (s->n_pin >= RS_PIN_CAP) { s->lost++; s->reason |= RS_STOP_FULL; return; }
	rs_pin_event *e = &s->pin_ev[s->n_pin++];
	e->cycle = s->avr->cycle; e->port = c->port; e->pin = c->pin;
	e->level = (uint8_t)lvl; e->external = (uint8_t)(s->external != 0);
	e->driven = (uint8_t)drv;
	if (c->stop && !s->external)
		s->reason |= RS_STOP_PIN & s->stop_mask;
	if (s->n_pin >= RS_PIN_CAP) s->reason |= RS_STOP_FULL;
}

/* A firmware pin: watched, and never driven by the host (whose pins are the MCU's inputs). */
static int rs_firmware_pin(rs_sim *s, int p, int i)
{
	return s->pins[p][i].watched && !(s->host_driven[p] >> i & 1);
}

/* Whether Timer0's compare output drives pin i of port p (TCCR0A's COM0A bits for OC0A =
 * PD6, COM0B for OC0B = PD5, datasheet 15.9.1); simavr 1.6 moves no other timer's pins. */
static int rs_timer0_owns(rs_sim *s, int p, int i)
{
	uint8_t tccr0a = s->avr->data[0x44];
	if (p != 2 || !(s->ddr[p] >> i & 1))
		return 0;
	if (i == 6) return (tccr0a >> 6 & 3) != 0;
	if (i == 5) return (tccr0a >> 4 & 3) != 0;
	return 0;
}

/* Raise the pins a PORT write moved off their timer's level back to it (see rs_pin_notify). */
static void rs_oc_restore(rs_sim *s)
{
	s->oc_any = 0;
	for (int p = 0; p < RS_NPORTS; p++) {
		uint8_t m = s->oc_pending[p];
		s->oc_pending[p] = 0;
		for (int i = 0; m; i++, m >>= 1)
			if (m & 1) {
				s->restoring = 1;
				avr_raise_irq(s->pins[p][i].irq,
						(uint32_t)s->level[p][i] | AVR_IOPORT_OUTPUT);
				s->restoring = 0;
			}
	}
}

static void rs_pin_notify(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	rs_pin_ctx *c = (rs_pin_ctx *)param;
	rs_sim *s = c->sim;
	int lvl = (value & 0xff) ? 1 : 0;  /* the timer raises with AVR_IOPORT_OUTPUT set: mask */
	if (s->restoring)
		return;
	/* simavr 1.6 raises every output pin of a port with its PORT bit whenever PORT is
	 * written (a digitalWrite on another pin of the port), a pin its timer drives too; on
	 * the chip the compare output overrides PORT (datasheet 15.5.3): the raise is not
	 * recorded, and once the instruction is done (simavr stores an IRQ's value after its
	 * hooks ran) the pin is raised back to the timer's level (rs_oc_restore), so simavr's
	 * next timer edge on it is raised again rather than filtered as no change. */
	if (!s->external && s->port_write_cycle[c->port] == s->avr->cycle
			&& rs_timer0_owns(s, c->port, c->pin) && s->level[c->port][c->pin] >= 0
			&& lvl != s->level[c->port][c->pin]) {
		s->oc_glitches++;
		s->oc_pending[c->port] |= (uint8_t)(1u << c->pin);
		s->oc_any = 1;
		return;
	}
	s->oc_pending[c->port] &= (uint8_t)~(1u << c->pin);  /* the pin moved on its own */
	if (!s->external && !(s->host_driven[c->port] >> c->pin & 1)
			&& !(s->ddr[c->port] >> c->pin & 1)) {
		/* An input of the firmware's: simavr raises its pull-up (or a timer's compare
		 * output, which the chip connects only to an output), nothing drives it. Before
		 * the pin was first driven (since power-on or a reset) the board holds its
		 * undriven level anyway: nothing to record. */
		if (s->drove[c->port] >> c->pin & 1)
			rs_pin_record(s, c, s->portv[c->port] >> c->pin & 1, 0);
		return;
	}
	rs_pin_record(s, c, lvl, 1);
}

static avr_cycle_count_t rs_sample_timer(avr_t *avr, avr_cycle_count_t when, void *param)
{
	(void)avr; (void)when;
	rs_sim *s = (rs_sim *)param;
	s->sample_due = 1;
	s->n_samples++;
	if (!s->serve)
		s->reason |= RS_STOP_SAMPLE & s->stop_mask;
	return 0;
}

/* Cycles from a conversion's start to its sample-and-hold: 1.5 ADC clocks (datasheet 24.4)
 * of the prescaler the firmware set in ADCSRA's ADPS bits (division 2, 2, 4 ... 128). */
static uint32_t rs_sample_delay_now(rs_sim *s)
{
	if (s->sample_delay)
		return s->sample_delay;
	unsigned adps = s->avr->data[0x7A] & 7u;
	return 3u * (adps ? 1u << adps : 2u) / 2u;
}

static void rs_adc_notify(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	rs_sim *s = (rs_sim *)param;
	union { avr_adc_mux_t mux; uint32_t v; } e;
	e.v = value;
	if (s->serve) {            /* the sample log replaces the start records */
		if (e.mux.kind == ADC_MUX_SINGLE) {
			s->sample_ch = e.mux.src;
			uint32_t delay = rs_sample_delay_now(s);
			s->sample_cycle = s->avr->cycle + delay;
			avr_cycle_timer_register(s->avr, delay, rs_sample_timer, s);
		}
		return;
	}
	if (s->n_adc >= RS_ADC_CAP) { s->lost++; s->reason |= RS_STOP_FULL; return; }
	rs_adc_event *a = &s->adc_ev[s->n_adc++];
	a->cycle = s->avr->cycle; a->kind = e.mux.kind; a->src = e.mux.src;
	a->delay = rs_sample_delay_now(s);
	s->reason |= RS_STOP_ADC & s->stop_mask;
	if (e.mux.kind == ADC_MUX_SINGLE)
		avr_cycle_timer_register(s->avr, a->delay, rs_sample_timer, s);
	if (s->n_adc >= RS_ADC_CAP) s->reason |= RS_STOP_FULL;
}

static void rs_uart_out_notify(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	rs_sim *s = (rs_sim *)param;
	if (s->n_tx >= RS_TX_CAP) { s->lost++; s->reason |= RS_STOP_FULL; return; }
	s->tx[s->n_tx].cycle = s->avr->cycle;
	s->tx[s->n_tx].byte = value & 0xff;
	s->n_tx++;
	s->reason |= RS_STOP_UART & s->stop_mask;
	if (s->n_tx >= RS_TX_CAP) s->reason |= RS_STOP_FULL;
}

/* Push queued host bytes into the UART's input FIFO while it says XON. */
static void rs_uart_pump(rs_sim *s)
{
	while (s->xon && s->rx_head != s->rx_tail) {
		uint8_t b = s->rxq[s->rx_tail];
		s->rx_tail = (s->rx_tail + 1) % RS_RXQ_CAP;
		s->rx_fed++;
		avr_raise_irq(s->uart_in, b);   /* may call back XOFF synchronously */
	}
}

static void rs_xon_notify(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq; (void)value;
	rs_sim *s = (rs_sim *)param;
	s->xon = 1;
	rs_uart_pump(s);
}

static void rs_xoff_notify(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	rs_sim *s = (rs_sim *)param;
	if (value) { s->xon = 0; s->xoff_count++; }
}

/*
 * An MCU reset (simavr's avr_reset: the watchdog, or any other) zeroes every IO register:
 * the pins are inputs again (DDR = 0, PORT = 0) and PINx reads 0. Record its cycle and stop
 * the run (the host sets the board's undriven levels); forget the cached output levels and
 * let the pins' next raise through (simavr filters a raise of the value an IRQ already has,
 * which is the level from before the reset), so the re-run setup() is seen; and raise the
 * host-driven inputs again with their levels, which the pins keep on a real board.
 */
static void rs_io_reset(avr_io_t *io)
{
	rs_sim *s = (rs_sim *)((char *)io - offsetof(rs_sim, reset_io));
	if (s->n_reset >= RS_RESET_CAP) { s->lost++; s->reason |= RS_STOP_FULL; return; }
	s->resets[s->n_reset++] = s->avr->cycle;
	s->reason |= RS_STOP_PIN & s->stop_mask;
	s->sample_due = 0;         /* simavr dropped the cycle timers: no conversion goes on */
	memset(s->ddr, 0, sizeof(s->ddr));   /* every pin an input, no pull-up: the host */
	memset(s->portv, 0, sizeof(s->portv)); /* applies the board's undriven levels */
	memset(s->drove, 0, sizeof(s->drove));
	for (int p = 0; p < RS_NPORTS; p++)
		for (int i = 0; i < 8; i++) {
			rs_pin_ctx *c = &s->pins[p][i];
			if (!c->watched) continue;
			avr_irq_t *irq = avr_io_getirq(s->avr, AVR_IOCTL_IOPORT_GETIRQ('B' + p), i);
			if (!irq) continue;
			if (!(s->host_driven[p] >> i & 1)) {  /* an output of the firmware's */
				s->level[p][i] = -1;
				s->driven[p][i] = -1;
				irq->flags |= IRQ_FLAG_INIT;
			} else if (s->level[p][i] >= 0) {
				irq->flags |= IRQ_FLAG_INIT;
				s->external = 1;
				avr_raise_irq(irq, (uint32_t)s->level[p][i]);
				s->external = 0;
			}
		}
}

/*
 * DDRx written (simavr raises the new value before it stores it and updates the pins): a
 * firmware pin turned into an output is driven with its PORT bit; one turned back into an
 * input (pinMode(INPUT) mid-run) is no longer driven: high-impedance, or pulled up if its
 * PORT bit is set (INPUT_PULLUP).
 */
static void rs_ddr_notify(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	struct rs_port_ctx *pc = (struct rs_port_ctx *)param;
	rs_sim *s = pc->sim;
	int p = pc->port;
	uint8_t ddr = (uint8_t)value, changed = (uint8_t)(ddr ^ s->ddr[p]);
	s->ddr_ever[p] |= ddr;
	s->drove[p] |= ddr;
	s->ddr[p] = ddr;
	for (int i = 0; i < 8; i++)
		if ((changed >> i & 1) && rs_firmware_pin(s, p, i)
				&& (s->drove[p] >> i & 1))
			rs_pin_record(s, &s->pins[p][i], s->portv[p] >> i & 1, ddr >> i & 1);
}

/* PORTx written: on a firmware input pin this switches its pull-up (driven pins follow
 * their pin IRQ, which a timer may raise too). */
static void rs_port_notify(avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	struct rs_port_ctx *pc = (struct rs_port_ctx *)param;
	rs_sim *s = pc->sim;
	int p = pc->port;
	uint8_t v = (uint8_t)value, changed = (uint8_t)(v ^ s->portv[p]);
	s->portv[p] = v;
	s->port_write_cycle[p] = s->avr->cycle;  /* simavr raises the output pins next */
	for (int i = 0; i < 8; i++)
		if ((changed >> i & 1) && !(s->ddr[p] >> i & 1) && rs_firmware_pin(s, p, i)
				&& (s->drove[p] >> i & 1))
			rs_pin_record(s, &s->pins[p][i], v >> i & 1, 0);
}

uint8_t rs_ddr_ever(rs_sim *s, int port)
{
	return RS_PORT_OK(port) ? s->ddr_ever[port] : 0;
}

/*
 * EECR written (a second writer beside simavr's EEPROM, which simavr dispatches to both):
 * EERE or EEPE starts an access. simavr 1.6 completes a write at once; the chip takes
 * 3.3 ms (ATmega328P datasheet, table 8-2) and an access that starts within that time waits
 * for it (avr-libc polls EEPE). Count those accesses, with their first and last cycle.
 */
static void rs_eecr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	(void)addr;
	rs_sim *s = (rs_sim *)param;
	if (!(v & 3u))
		return;
	uint64_t c = avr->cycle;
	if (s->ee_written && c - s->ee_write_cycle < s->ee_twd) {
		if (!s->ee_wait_n++) s->ee_wait_first = c;
		s->ee_wait_last = c;
	}
	if (v & 2u) { s->ee_written = 1; s->ee_write_cycle = c; }
}

/* out3: accesses that would have waited for a write, the first's cycle, the last's. */
void rs_eeprom_waits(rs_sim *s, uint64_t *out3)
{
	out3[0] = s->ee_wait_n; out3[1] = s->ee_wait_first; out3[2] = s->ee_wait_last;
}

unsigned rs_take_resets(rs_sim *s, uint64_t *out, unsigned max)
{
	unsigned n = s->n_reset < max ? s->n_reset : max;
	memcpy(out, s->resets, n * sizeof(*out));
	memmove(s->resets, s->resets + n, (s->n_reset - n) * sizeof(*out));
	s->n_reset -= n;
	return n;
}

const char *rs_log(void) { g_log[g_log_len] = 0; return g_log; }
void rs_log_clear(void) { g_log_len = 0; g_log[0] = 0; }

/*
 * simavr 1.6 logs a data access outside RAM (a stack overflow, a wild pointer) and flags a
 * crash, but then performs it: Debian's build writes avr->data[addr] for any 16-bit addr,
 * up to 62 KiB past the RAM buffer, into the host's heap (and reads flash past its end at a
 * runaway PC). Give both buffers every address an instruction can reach, so a crashing
 * sketch corrupts only memory the simulator owns: data the whole 16-bit space, flash every
 * byte a 16-bit word address reaches plus one 32-bit opcode. The padding reads as erased
 * flash (0xFF) and zeroed RAM.
 */
#define RS_DATA_SPAN 0x10000u
#define RS_FLASH_SPAN (0x20000u + 4u)

static int rs_pad_memory(avr_t *avr)
{
	size_t ram = (size_t)avr->ramend + 1u, rom = (size_t)avr->flashend + 1u;
	size_t data_n = ram > RS_DATA_SPAN ? ram : RS_DATA_SPAN;
	size_t flash_n = rom + 4u > RS_FLASH_SPAN ? rom + 4u : RS_FLASH_SPAN;
	uint8_t *data = calloc(1, data_n), *flash = malloc(flash_n);
	if (!data || !flash) { free(data); free(flash); return -1; }
	memcpy(data, avr->data, ram);
	memset(flash, 0xff, flash_n);
	memcpy(flash, avr->flash, rom);
	free(avr->data); free(avr->flash);
	avr->data = data; avr->flash = flash;
	return 0;
}

/* The bytes the data and flash buffers hold (glibc's malloc_usable_size: at least asked). */
void rs_buffer_bytes(rs_sim *s, uint64_t *out2)
{
	out2[0] = malloc_usable_size(s->avr->data);
	out2[1] = malloc_usable_size(s->avr->flash);
}

rs_sim *rs_new(const char *elf_path, const char *mcu, uint32_t freq_hz,
		uint32_t vcc_mv, uint32_t avcc_mv, uint32_t aref_mv)
{
	avr_global_logger_set(rs_logger);
	elf_firmware_t fw;
	memset(&fw, 0, sizeof(fw));
	if (elf_read_firmware(elf_path, &fw) != 0)
		return NULL;
	avr_t *avr = avr_make_mcu_by_name(mcu);
	if (!avr)
		return NULL;
	rs_sim *s = calloc(1, sizeof(*s));
	if (!s)
		return NULL;
	s->avr = avr;
	avr_init(avr);
	if (rs_pad_memory(avr) != 0) {
		avr_terminate(avr);
		free(avr);
		free(s);
		return NULL;
	}
	avr->log = LOG_WARNING;
	avr->sleep = rs_no_sleep;
	/* simavr 1.6 polls a low INT0/INT1 pin every cycle (a cycle timer) while ISC = 00, even
	 * with the interrupt disabled, from the moment a host drives it low until it goes high;
	 * off by default (rs_set_strict_level_int), a low level then acts like a falling edge. */
	avr_extint_set_strict_lvl_trig(avr, 0, 0);
	avr_extint_set_strict_lvl_trig(avr, 1, 0);
	avr_load_firmware(avr, &fw);
	avr->frequency = freq_hz;
	/* simavr 1.6 falls back to a 3.3 V reference when these are 0: set them in mV */
	avr->vcc = vcc_mv; avr->avcc = avcc_mv; avr->aref = aref_mv;

	uint32_t flags = 0;    /* no poll usleep, no stdio echo */
	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);

	s->rx_limit = RS_RXQ_DEFAULT;
	s->sample_delay = 0;       /* follow the prescaler: 192 cycles at Arduino's 128 */
	memset(s->level, -1, sizeof(s->level));
	memset(s->port_write_cycle, 0xff, sizeof(s->port_write_cycle));  /* no write yet */
	memset(s->driven, -1, sizeof(s->driven));
	for (int p = 0; p < RS_NPORTS; p++)
		for (int i = 0; i < 8; i++) {
			s->pins[p][i].sim = s; s->pins[p][i].port = (uint8_t)p; s->pins[p][i].pin = (uint8_t)i;
		}
	s->adc_base = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, 0);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_OUT_TRIGGER),
			rs_adc_notify, s);
	s->uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
			rs_uart_out_notify, s);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
			rs_xon_notify, s);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
			rs_xoff_notify, s);
	for (int p = 0; p < RS_NPORTS; p++) {
		s->port_ctx[p].sim = s; s->port_ctx[p].port = (uint8_t)p;
		avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B' + p),
				IOPORT_IRQ_DIRECTION_ALL), rs_ddr_notify, &s->port_ctx[p]);
		avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B' + p),
				IOPORT_IRQ_REG_PORT), rs_port_notify, &s->port_ctx[p]);
	}
	s->ee_twd = (uint32_t)(freq_hz / 1000u * 33u / 10u);   /* 3.3 ms */
	avr_register_io_write(avr, 0x3F, rs_eecr_write, s);   /* EECR */
	s->reset_io.kind = "rs_reset";
	s->reset_io.reset = rs_io_reset;
	avr_register_io(avr, &s->reset_io);   /* after avr_init's reset: later resets only */
	return s;
}

static void rs_replay_free(rs_sim *s)
{
	free(s->rp_mv); free(s->rp_ch); free(s->rp_cycle); free(s->rp_port); free(s->rp_pin);
	free(s->rp_level);
	s->rp_mv = NULL; s->rp_ch = NULL; s->rp_cycle = NULL; s->rp_port = s->rp_pin = NULL;
	s->rp_level = NULL;
	s->replay = 0;
}

static void rs_sched_free(rs_sim *s)
{
	free(s->sc_lo); free(s->sc_hi); free(s->sc_mv);
	s->sc_lo = s->sc_hi = NULL; s->sc_mv = NULL;
	s->n_sc = s->i_sc = 0;
}

void rs_free(rs_sim *s)
{
	if (!s) return;
	rs_replay_free(s);
	rs_sched_free(s);
	avr_terminate(s->avr);
	free(s->avr);
	free(s);
}

int rs_watch_pin(rs_sim *s, int port, int pin, int stop)
{
	if (port < 0 || port >= RS_NPORTS || pin < 0 || pin > 7) return -1;
	rs_pin_ctx *c = &s->pins[port][pin];
	c->stop = (uint8_t)(stop != 0);
	if (!c->watched) {
		avr_irq_t *irq = avr_io_getirq(s->avr, AVR_IOCTL_IOPORT_GETIRQ('B' + port), pin);
		if (!irq) return -1;
		c->irq = irq;
		avr_irq_register_notify(irq, rs_pin_notify, c);
		c->watched = 1;
		/* An output pin starts unknown (-1): its first level, e.g. pinMode(OUTPUT) after
		 * digitalWrite(LOW) (a DDR write raising the PORT level it already had), is a
		 * change the board must see. */
		s->level[port][pin] = stop ? -1 : (int8_t)((irq->value & 0xff) != 0);
		s->driven[port][pin] = stop ? -1 : 1;
	}
	return 0;
}

void rs_set_strict_level_int(rs_sim *s, int on)
{
	avr_extint_set_strict_lvl_trig(s->avr, 0, (uint8_t)(on != 0));
	avr_extint_set_strict_lvl_trig(s->avr, 1, (uint8_t)(on != 0));
}

/* Pending cycle timers (simavr's pool holds at most MAX_CYCLE_TIMERS). */
unsigned rs_cycle_timer_count(rs_sim *s)
{
	unsigned n = 0;
	for (avr_cycle_timer_slot_p t = s->avr->cycle_timers.timer; t; t = t->next) n++;
	return n;
}

int rs_pin_level(rs_sim *s, int port, int pin)
{
	return RS_PORT_OK(port) && RS_PIN_OK(pin) ? s->level[port][pin] : -1;
}

int rs_port_state(rs_sim *s, int port, uint8_t *out3)
{
	avr_ioport_state_t st;
	if (!RS_PORT_OK(port)) return -1;
	if (avr_ioctl(s->avr, AVR_IOCTL_IOPORT_GETSTATE('B' + port), &st) != 0) return -1;
	out3[0] = st.port; out3[1] = st.ddr; out3[2] = st.pin;
	return 0;
}

void rs_set_pin(rs_sim *s, int port, int pin, int level)
{
	if (!RS_PORT_OK(port) || !RS_PIN_OK(pin)) return;
	avr_irq_t *irq = avr_io_getirq(s->avr, AVR_IOCTL_IOPORT_GETIRQ('B' + port), pin);
	s->host_driven[port] |= (uint8_t)(1u << pin);
	s->external = 1;
	avr_raise_irq(irq, level ? 1 : 0);
	s->external = 0;
}

void rs_set_adc_mv(rs_sim *s, int channel, uint32_t mv)
{
	if (channel < 0 || channel > ADC_IRQ_ADC15 - ADC_IRQ_ADC0) return;  /* an IRQ of the ADC's */
	avr_raise_irq(s->adc_base + ADC_IRQ_ADC0 + channel, mv);
}

uint8_t rs_read_data(rs_sim *s, uint16_t addr) { return s->avr->data[addr]; }

void rs_set_stop_mask(rs_sim *s, unsigned mask) { s->stop_mask = mask; }

uint64_t rs_cycle(rs_sim *s) { return s->avr->cycle; }
int rs_state(rs_sim *s) { return s->avr->state; }
unsigned rs_lost(rs_sim *s) { return s->lost; }

void rs_set_sample_delay(rs_sim *s, uint32_t cycles) { s->sample_delay = cycles; }
uint64_t rs_samples(rs_sim *s) { return s->n_samples; }
void rs_sample_taken(rs_sim *s) { s->sample_due = 0; }

/*
 * Replay a recorded stimulus from C: ADC millivolts raised at each sample instant (one value
 * per single-ended conversion, in order) and host pin changes at their cycles, both applied
 * between instructions exactly as a host would between rs_run calls.
 */
int rs_replay_load(rs_sim *s, const uint32_t *mv, const uint8_t *ch, uint64_t n_mv,
		const uint64_t *cycle, const uint8_t *port, const uint8_t *pin, const uint8_t *level,
		uint64_t n_pin)
{
	rs_replay_free(s);
	s->rp_mv = malloc((n_mv + 1) * sizeof(uint32_t)); s->rp_ch = malloc(n_mv + 1);
	s->rp_cycle = malloc((n_pin + 1) * sizeof(uint64_t));
	s->rp_port = malloc(n_pin + 1); s->rp_pin = malloc(n_pin + 1); s->rp_level = malloc(n_pin + 1);
	if (!s->rp_mv || !s->rp_ch || !s->rp_cycle || !s->rp_port || !s->rp_pin || !s->rp_level) {
		rs_replay_free(s);
		return -1;
	}
	memcpy(s->rp_mv, mv, n_mv * sizeof(uint32_t)); memcpy(s->rp_ch, ch, n_mv);
	memcpy(s->rp_cycle, cycle, n_pin * sizeof(uint64_t));
	memcpy(s->rp_port, port, n_pin); memcpy(s->rp_pin, pin, n_pin);
	memcpy(s->rp_level, level, n_pin);
	s->n_rp_mv = n_mv; s->n_rp_pin = n_pin; s->i_rp_mv = s->i_rp_pin = 0;
	s->replay = 1;
	return 0;
}

uint64_t rs_replay_left(rs_sim *s) { return (s->n_rp_mv - s->i_rp_mv) + (s->n_rp_pin - s->i_rp_pin); }

static void rs_replay_step(rs_sim *s)
{
	while (s->i_rp_pin < s->n_rp_pin && s->avr->cycle >= s->rp_cycle[s->i_rp_pin]) {
		uint64_t i = s->i_rp_pin++;
		rs_set_pin(s, s->rp_port[i], s->rp_pin[i], s->rp_level[i]);
	}
	if (s->sample_due) {
		s->sample_due = 0;
		if (s->i_rp_mv < s->n_rp_mv) {
			uint64_t i = s->i_rp_mv++;
			rs_set_adc_mv(s, s->rp_ch[i], s->rp_mv[i]);
		}
	}
}

/*
 * Serve mode: at each sample instant, raise the schedule's millivolts if the instant lies in
 * one of its intervals, before `sc_end`, with the ADC reference it was computed for, and no
 * watched output pin has changed in this run (the host must apply that edge first); else
 * stop so the host serves it. Unconnected channels read 0 V. Every instant is logged.
 */
void rs_serve(rs_sim *s, int channel)
{
	s->serve = 1;
	s->serve_channel = channel;
	s->sc_end = 0;
}

int rs_sched_load(rs_sim *s, const uint64_t *lo, const uint64_t *hi, const uint32_t *mv,
		uint64_t n, int refs)
{
	rs_sched_free(s);         /* the end (rs_sched_end) stays as the host set it */
	if (!n) return 0;
	s->sc_lo = malloc(n * sizeof(uint64_t)); s->sc_hi = malloc(n * sizeof(uint64_t));
	s->sc_mv = malloc(n * sizeof(uint32_t));
	if (!s->sc_lo || !s->sc_hi || !s->sc_mv) { rs_sched_free(s); return -1; }
	memcpy(s->sc_lo, lo, n * sizeof(uint64_t)); memcpy(s->sc_hi, hi, n * sizeof(uint64_t));
	memcpy(s->sc_mv, mv, n * sizeof(uint32_t));
	s->n_sc = n; s->i_sc = 0; s->sc_refs = refs;
	return 0;
}

void rs_sched_end(rs_sim *s, uint64_t end) { s->sc_end = end; }

static void rs_serve_sample(rs_sim *s)
{
	s->sample_due = 0;
	if (s->n_smp >= RS_SAMPLE_CAP) { s->lost++; s->reason |= RS_STOP_FULL; return; }
	rs_sample_event *e = &s->smp[s->n_smp++];
	uint64_t c = s->sample_cycle;
	e->cycle = c; e->channel = (uint8_t)s->sample_ch; e->mv = 0; e->served = 1;
	if (s->n_smp >= RS_SAMPLE_CAP) s->reason |= RS_STOP_FULL;
	if (s->sample_ch != s->serve_channel)
		return;                /* unconnected input: simavr reads 0 V */
	if (!(s->reason & RS_STOP_PIN) && c < s->sc_end
			&& (s->avr->data[0x7C] >> 6) == s->sc_refs) {
		while (s->i_sc < s->n_sc && s->sc_hi[s->i_sc] < c) s->i_sc++;
		if (s->i_sc < s->n_sc && s->sc_lo[s->i_sc] <= c) {
			e->mv = s->sc_mv[s->i_sc];
			rs_set_adc_mv(s, s->serve_channel, e->mv);
			return;
		}
	}
	e->served = 0;
	s->reason |= RS_STOP_SAMPLE;
}

unsigned rs_take_samples(rs_sim *s, rs_sample_event *out, unsigned max)
{
	unsigned n = s->n_smp < max ? s->n_smp : max;
	memcpy(out, s->smp, n * sizeof(*out));
	memmove(s->smp, s->smp + n, (s->n_smp - n) * sizeof(*out));
	s->n_smp -= n;
	return n;
}

/* Run until cycle `until` (an instruction may overshoot by its length) or a stop event. */
unsigned rs_run(rs_sim *s, uint64_t until)
{
	avr_t *avr = s->avr;
	s->reason = 0;
	if (s->replay) {
		rs_replay_step(s);
		while (avr->cycle < until) {
			int st = avr_run(avr);
			if (s->oc_any) rs_oc_restore(s);
			if (st == cpu_Done || st == cpu_Crashed) { s->reason |= RS_STOP_DONE; break; }
			rs_replay_step(s);
			if (s->reason) break;
		}
		return s->reason;
	}
	if (s->serve) {
		while (avr->cycle < until) {
			int st = avr_run(avr);
			if (s->oc_any) rs_oc_restore(s);
			if (st == cpu_Done || st == cpu_Crashed) { s->reason |= RS_STOP_DONE; break; }
			if (s->sample_due) rs_serve_sample(s);
			if (s->reason) break;
		}
		return s->reason;
	}
	while (avr->cycle < until) {
		int st = avr_run(avr);
		if (s->oc_any) rs_oc_restore(s);
		if (st == cpu_Done || st == cpu_Crashed) { s->reason |= RS_STOP_DONE; break; }
		if (s->reason) break;
	}
	return s->reason;
}

/* Buffered events: pins | ADC starts << 1 | TX bytes << 2 | lost << 3 | samples << 4
 * | resets << 5. */
unsigned rs_buffered(rs_sim *s)
{
	return (s->n_pin != 0) | (s->n_adc != 0) << 1 | (s->n_tx != 0) << 2 | (s->lost != 0) << 3
		| (s->n_smp != 0) << 4 | (s->n_reset != 0) << 5;
}

/* Move up to max records of size bytes from the front of buf (count records) to out. */
static unsigned take_front(void *out, void *buf, unsigned *count, size_t size, unsigned max)
{
	unsigned n = *count < max ? *count : max;
	memcpy(out, buf, n * size);
	memmove(buf, (char *)buf + n * size, (*count - n) * size);
	*count -= n;
	return n;
}

unsigned rs_take_pins(rs_sim *s, rs_pin_event *out, unsigned max)
{
	return take_front(out, s->pin_ev, &s->n_pin, sizeof(*out), max);
}

unsigned rs_take_adc(rs_sim *s, rs_adc_event *out, unsigned max)
{
	return take_front(out, s->adc_ev, &s->n_adc, sizeof(*out), max);
}

unsigned rs_take_tx(rs_sim *s, rs_tx_byte *out, unsigned max)
{
	return take_front(out, s->tx, &s->n_tx, sizeof(*out), max);
}

/*
 * Queue host->MCU bytes; they enter the UART FIFO only while it signals XON. The queue stands
 * for the USB-serial adapter's buffer: what does not fit is dropped and counted, as a real
 * adapter loses bytes the Nano cannot take, instead of failing. Returns the bytes accepted.
 */
unsigned rs_uart_send(rs_sim *s, const uint8_t *buf, unsigned n)
{
	unsigned used = (s->rx_head + RS_RXQ_CAP - s->rx_tail) % RS_RXQ_CAP;
	unsigned room = s->rx_limit > used ? s->rx_limit - used : 0;
	unsigned take = n < room ? n : room;
	for (unsigned i = 0; i < take; i++) {
		s->rxq[s->rx_head] = buf[i];
		s->rx_head = (s->rx_head + 1) % RS_RXQ_CAP;
	}
	s->rx_dropped += n - take;
	rs_uart_pump(s);
	return take;
}

/* Depth of the host queue in bytes (1 .. RS_RXQ_CAP - 1); returns the depth in force. */
unsigned rs_uart_set_limit(rs_sim *s, unsigned n)
{
	if (n >= 1 && n < RS_RXQ_CAP)
		s->rx_limit = n;
	return s->rx_limit;
}

uint64_t rs_uart_dropped(rs_sim *s) { return s->rx_dropped; }
uint64_t rs_oc_glitches(rs_sim *s) { return s->oc_glitches; }
unsigned rs_uart_pending(rs_sim *s) { return (s->rx_head + RS_RXQ_CAP - s->rx_tail) % RS_RXQ_CAP; }
uint64_t rs_uart_fed(rs_sim *s) { return s->rx_fed; }
uint64_t rs_uart_xoffs(rs_sim *s) { return s->xoff_count; }
int rs_uart_xon(rs_sim *s) { return s->xon; }

int rs_eeprom(rs_sim *s, uint8_t *buf, uint16_t offset, uint32_t size, int write)
{
	avr_eeprom_desc_t d = { .ee = buf, .offset = offset, .size = size };
	return avr_ioctl(s->avr, write ? AVR_IOCTL_EEPROM_SET : AVR_IOCTL_EEPROM_GET, &d);
}
