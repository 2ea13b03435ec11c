/* A tiny ATmega2560 program that exercises every wire of the HIL harness (tests/hil/hil_test.cpp)
 * with the real firmware's pin map: servo pulses on Timer4/Timer5 (fast PWM mode 14, ICR = 39999,
 * /8: 0.5 us ticks, 50 Hz), pots on ADC0..5 against AVcc, e-stop on PE4, UART0 at 1 Mbaud.
 *
 * UART0 commands (polled, one byte each, arguments follow):
 *   0x00..0x7F          echoed back
 *   0x80 | k, lo, hi    OCR of channel k (0..5) = hi:lo ticks; replies 0x80 | k
 *   0x88 | k            detach channel k (COM bits cleared); replies 0x88 | k
 *   0x90 | k            one ADC conversion of ADCk; replies lo, hi
 *   0xA0                replies PINE
 *   0xA8 | k            attach channel k again (non-inverting); replies 0xA8 | k
 *   0xA1                replies MCUSR as it was at reset (WDRF = 0x08 after a watchdog reset)
 *   0xB0                replies the count of bytes received so far, lo, hi
 *   0xC0                raw echo from now on: every byte, commands included, comes back
 *   0xD0                replies 0xD0, then hangs with the watchdog on (15 ms): an MCU reset
 * Anything else is answered with 0xFF.
 */
#include <avr/io.h>
#include <avr/wdt.h>
#include <stdint.h>

#define INITIAL_OCR(k) ((uint16_t)(3000u + 200u * (k))) /* 1.5005 ms .. 2.5005 ms */

static volatile uint16_t* const ocr[6] = {&OCR4A, &OCR4B, &OCR4C, &OCR5A, &OCR5B, &OCR5C};
static volatile uint8_t* const tccra[6] = {&TCCR4A, &TCCR4A, &TCCR4A, &TCCR5A, &TCCR5A, &TCCR5A};
static const uint8_t com1_bit[3] = {COM4A1, COM4B1, COM4C1}; /* same positions on Timer5 */
static const uint8_t com0_bit[3] = {COM4A0, COM4B0, COM4C0};
static uint16_t received;
static uint8_t reset_cause;

static uint8_t rx(void) {
  while (!(UCSR0A & (1 << RXC0))) {
  }
  ++received;
  return UDR0;
}

static void tx(uint8_t b) {
  while (!(UCSR0A & (1 << UDRE0))) {
  }
  UDR0 = b;
}

static uint16_t adc_read(uint8_t ch) {
  ADMUX = (1 << REFS0) | (ch & 0x07); /* AVcc reference, right adjusted */
  ADCSRB &= (uint8_t)~(1 << MUX5);
  ADCSRA = (1 << ADEN) | (1 << ADSC) | (1 << ADPS2) | (1 << ADPS1) | (1 << ADPS0);
  while (ADCSRA & (1 << ADSC)) {
  }
  return ADC; /* ADCL first, then ADCH */
}

static void timers_init(void) {
  for (uint8_t k = 0; k < 6; ++k) *ocr[k] = INITIAL_OCR(k);
  ICR4 = 39999;
  ICR5 = 39999;
  TCCR4A = (1 << COM4A1) | (1 << COM4B1) | (1 << COM4C1) | (1 << WGM41);
  TCCR5A = (1 << COM5A1) | (1 << COM5B1) | (1 << COM5C1) | (1 << WGM51);
  TCCR4B = (1 << WGM43) | (1 << WGM42) | (1 << CS41);
  TCCR5B = (1 << WGM53) | (1 << WGM52) | (1 << CS51);
  DDRH |= (1 << PH3) | (1 << PH4) | (1 << PH5);
  DDRL |= (1 << PL3) | (1 << PL4) | (1 << PL5);
}

int main(void) {
  reset_cause = MCUSR;
  MCUSR = 0;
  wdt_disable(); /* a watchdog reset leaves it running */
  DDRE &= (uint8_t)~(1 << PE4); /* e-stop: input with pull-up, normally-closed to GND */
  PORTE |= (1 << PE4);
  timers_init();
  UCSR0A = (1 << U2X0);
  UBRR0 = 1; /* 16 MHz / (8 * (1 + 1)) = 1 Mbaud */
  UCSR0C = (1 << UCSZ01) | (1 << UCSZ00);
  UCSR0B = (1 << RXEN0) | (1 << TXEN0);

  for (;;) {
    const uint8_t c = rx();
    if (c < 0x80) {
      tx(c);
    } else if ((c & 0xF8) == 0x80 && (c & 7) < 6) {
      const uint8_t lo = rx();
      const uint8_t hi = rx();
      *ocr[c & 7] = (uint16_t)((uint16_t)hi << 8 | lo);
      tx(c);
    } else if ((c & 0xF8) == 0x88 && (c & 7) < 6) {
      const uint8_t k = c & 7;
      *tccra[k] &= (uint8_t) ~((1 << com1_bit[k % 3]) | (1 << com0_bit[k % 3]));
      tx(c);
    } else if ((c & 0xF8) == 0xA8 && (c & 7) < 6) {
      const uint8_t k = c & 7;
      *tccra[k] |= (uint8_t)(1 << com1_bit[k % 3]);
      tx(c);
    } else if ((c & 0xF8) == 0x90 && (c & 7) < 6) {
      const uint16_t v = adc_read(c & 7);
      tx((uint8_t)v);
      tx((uint8_t)(v >> 8));
    } else if (c == 0xA0) {
      tx(PINE);
    } else if (c == 0xA1) {
      tx(reset_cause);
    } else if (c == 0xC0) {
      for (;;) tx(rx());
    } else if (c == 0xD0) {
      tx(c);
      wdt_enable(WDTO_15MS);
      for (;;) {
      }
    } else if (c == 0xB0) {
      const uint16_t n = received;
      tx((uint8_t)n);
      tx((uint8_t)(n >> 8));
    } else {
      tx(0xFF);
    }
  }
}
