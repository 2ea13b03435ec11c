#pragma once
// Shared by the programs that check code on the simulated ATmega2560 (tests/avr_run.cmake): output
// on UART0, which simavr prints, and a seeded xorshift32 generator. avr-gcc C++14, no library.

#include <avr/io.h>
#include <stdint.h>

namespace avr_check {

inline void put_char(char c) {
  while (!(UCSR0A & (1 << UDRE0))) {
  }
  UDR0 = static_cast<uint8_t>(c);
}

inline void put_string(const char* s) {
  while (*s) put_char(*s++);
}

inline void put_hex(uint32_t v) {
  for (int8_t shift = 28; shift >= 0; shift -= 4) put_char("0123456789abcdef"[(v >> shift) & 0xF]);
}

inline void put_number(uint16_t v) {
  char digits[6];
  uint8_t n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10);
    v = static_cast<uint16_t>(v / 10);
  } while (v != 0);
  while (n > 0) put_char(digits[--n]);
}

// xorshift32 with a fixed seed: the same sequence on every run.
inline uint32_t next_random() {
  static uint32_t state = 2463534242ul;
  state ^= state << 13;
  state ^= state >> 17;
  state ^= state << 5;
  return state;
}

}  // namespace avr_check
