#include "uart.hpp"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

namespace armkit {
namespace firmware {
namespace uart {
namespace {

// Powers of two so that the uint8_t indices wrap with a mask (256: by themselves). RX: 2.5 ms of
// continuous input at 1 Mbaud, almost four SETPOINT frames: at the full line rate the receive
// interrupt and the 1 kHz loop leave the main loop too little time to keep up, so a burst (frames
// that queued in a USB bridge or a pty while the reader was late) is absorbed here and worked off
// in the gaps of the 200 Hz stream; TX: four STATE frames.
constexpr uint16_t kRxSize = 256;
constexpr uint16_t kTxSize = 256;
static_assert((kRxSize & (kRxSize - 1)) == 0, "RX size: a power of two");

uint8_t g_rx[kRxSize];
volatile uint8_t g_rx_head;  // written by the RX interrupt; 256 entries: wraps by itself
volatile uint8_t g_rx_tail;  // written by read()
volatile uint16_t g_rx_dropped;
uint8_t g_tx[kTxSize];
volatile uint8_t g_tx_head;  // written by write(); 256 entries: the uint8_t wraps by itself
volatile uint8_t g_tx_tail;  // written by the UDRE interrupt

}  // namespace

void init() {
  // Normal speed: 16 MHz / (16·(0 + 1)) = 1 Mbaud exactly, with 16 samples per bit (U2X would
  // give the same rate with 8; simavr 1.6 also times bytes without U2X, so it emulates this one
  // at the real rate).
  UBRR0 = 0;
  UCSR0A = 0;
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);  // 8N1
  UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

bool read(uint8_t& b) {
  const uint8_t tail = g_rx_tail;
  if (tail == g_rx_head) return false;
  b = g_rx[tail];
  g_rx_tail = static_cast<uint8_t>(tail + 1);
  return true;
}

bool write(const uint8_t* data, uint8_t n) {
  uint8_t head = g_tx_head;
  const uint8_t used = static_cast<uint8_t>(head - g_tx_tail);
  if (static_cast<uint16_t>(kTxSize - 1 - used) < n) return false;
  for (uint8_t i = 0; i < n; ++i) g_tx[head++] = data[i];
  g_tx_head = head;
  // UCSR0B is memory-mapped (no single-instruction bit set) and the UDRE interrupt clears UDRIE0.
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    UCSR0B |= _BV(UDRIE0);
  }
  return true;
}

uint16_t rx_dropped() {
  uint16_t v;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    v = g_rx_dropped;
  }
  return v;
}

}  // namespace uart
}  // namespace firmware
}  // namespace armkit

// The receive interrupt runs for every byte (up to 100 000 a second) and nests in the control
// tick, so it is written out: the compiler's version saved and restored r0, r1, RAMPZ and five
// more registers (~85 cycles a byte with the entry and RETI; this one ~60). The same logic as
// in C: count a framing error or overrun, then store the byte unless the ring is full (counted
// too); the byte is stored before the head that publishes it.
ISR(USART0_RX_vect, ISR_NAKED) {
  using namespace armkit::firmware::uart;
  asm volatile(
      "push r24\n\t"
      "in r24, __SREG__\n\t"
      "push r24\n\t"
      "push r25\n\t"
      "push r30\n\t"
      "push r31\n\t"
      "lds r25, %[ucsra]\n\t"  // the status first: reading UDR0 moves the FIFO on
      "lds r24, %[udr]\n\t"
      "andi r25, %[errors]\n\t"
      "breq 1f\n\t"
      "lds r30, %[dropped]\n\t"  // ++g_rx_dropped
      "lds r31, %[dropped]+1\n\t"
      "adiw r30, 1\n\t"
      "sts %[dropped]+1, r31\n\t"
      "sts %[dropped], r30\n\t"
      "1:\n\t"
      "lds r30, %[head]\n\t"
      "mov r25, r30\n\t"  // next = (head + 1) & (kRxSize − 1)
      "inc r25\n\t"
      "andi r25, %[mask]\n\t"
      "lds r31, %[tail]\n\t"
      "cp r25, r31\n\t"
      "brne 2f\n\t"
      "lds r30, %[dropped]\n\t"  // full: ++g_rx_dropped, the byte is lost
      "lds r31, %[dropped]+1\n\t"
      "adiw r30, 1\n\t"
      "sts %[dropped]+1, r31\n\t"
      "sts %[dropped], r30\n\t"
      "rjmp 3f\n\t"
      "2:\n\t"
      "clr r31\n\t"  // Z = g_rx + head
      "subi r30, lo8(-(%[rx]))\n\t"
      "sbci r31, hi8(-(%[rx]))\n\t"
      "st Z, r24\n\t"
      "sts %[head], r25\n\t"
      "3:\n\t"
      "pop r31\n\t"
      "pop r30\n\t"
      "pop r25\n\t"
      "pop r24\n\t"
      "out __SREG__, r24\n\t"
      "pop r24\n\t"
      "reti" ::[ucsra] "n"(_SFR_MEM_ADDR(UCSR0A)),
      [udr] "n"(_SFR_MEM_ADDR(UDR0)), [errors] "n"(_BV(FE0) | _BV(DOR0)),
      [dropped] "i"(&g_rx_dropped), [head] "i"(&g_rx_head), [tail] "i"(&g_rx_tail),
      [mask] "n"(kRxSize - 1), [rx] "i"(g_rx));
}

// The transmit interrupt, written out for the same reason: the next byte of the ring to UDR0, or,
// with the ring empty, the interrupt disabled (write() enables it again).
ISR(USART0_UDRE_vect, ISR_NAKED) {
  using namespace armkit::firmware::uart;
  asm volatile(
      "push r24\n\t"
      "in r24, __SREG__\n\t"
      "push r24\n\t"
      "push r25\n\t"
      "push r30\n\t"
      "push r31\n\t"
      "lds r25, %[tail]\n\t"
      "lds r24, %[head]\n\t"
      "cp r25, r24\n\t"
      "brne 1f\n\t"
      "lds r24, %[ucsrb]\n\t"  // empty: UCSR0B &= ~UDRIE0
      "andi r24, %[not_udrie]\n\t"
      "sts %[ucsrb], r24\n\t"
      "rjmp 2f\n\t"
      "1:\n\t"
      "mov r30, r25\n\t"  // UDR0 = g_tx[tail]
      "clr r31\n\t"
      "subi r30, lo8(-(%[tx]))\n\t"
      "sbci r31, hi8(-(%[tx]))\n\t"
      "ld r24, Z\n\t"
      "sts %[udr], r24\n\t"
      "inc r25\n\t"  // 256 entries: the index wraps by itself
      "sts %[tail], r25\n\t"
      "2:\n\t"
      "pop r31\n\t"
      "pop r30\n\t"
      "pop r25\n\t"
      "pop r24\n\t"
      "out __SREG__, r24\n\t"
      "pop r24\n\t"
      "reti" ::[ucsrb] "n"(_SFR_MEM_ADDR(UCSR0B)),
      [not_udrie] "n"(static_cast<uint8_t>(~_BV(UDRIE0))), [udr] "n"(_SFR_MEM_ADDR(UDR0)),
      [head] "i"(&g_tx_head), [tail] "i"(&g_tx_tail), [tx] "i"(g_tx));
}
