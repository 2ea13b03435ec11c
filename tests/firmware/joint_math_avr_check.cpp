// Firmware check: the firmware's AVR-only arithmetic on the ATmega2560, against the portable
// code the host tests check. The PID (firmware/src/joint_pid.hpp): its assembly multiply
// (pid_detail::mul_small_magnitude_avr) gives the same bits as the portable version, and JointPid
// the same output and integral as a Pid<Q16> with the same coefficients on every step (Pid<Q16> on
// the AVR is held to the host's by firmware.fixed_avr_run). firmware/src/joint_math.hpp: the unit
// conversions on Fixed's AVR multiply (mul_shift_avr) give the 64-bit mul_shift's values, the
// inline 16×16-bit multiply (mul_u16_avr) and the pot map on it the C products'. Built with
// avr-g++ 5.4 and run in simavr by the CTest test firmware.joint_math_avr_run; prints "joint math
// avr: PASS" on UART0, or the number of the first failed check and its operands.

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "armkit/control/fixed_point.hpp"
#include "armkit/control/pid.hpp"
#include "joint_math.hpp"
#include "joint_pid.hpp"

#if !ARMKIT_FIXED_AVR_MULTIPLY
#error "this check is for the AVR multiply"
#endif

#include "avr_check.hpp"

namespace {

using avr_check::next_random;
using avr_check::put_char;
using avr_check::put_hex;
using avr_check::put_string;

using armkit::Pid;
using armkit::Q16;
using armkit::firmware::joint_pid_coefficients;
using armkit::firmware::JointPid;
namespace fw = armkit::firmware;
namespace pd = armkit::firmware::pid_detail;

// A value of random bit length (0..32 bits) and random bits.
uint32_t next_bits() {
  const uint8_t bits = static_cast<uint8_t>(next_random() % 33);
  const uint32_t mask = bits == 0 ? 0ul : (0xFFFFFFFFul >> (32 - bits));
  return next_random() & mask;
}

uint16_t g_failed_check;
void fail(uint16_t check, int32_t a, int32_t b, int32_t c) {
  if (g_failed_check != 0) return;
  g_failed_check = check;
  put_string("joint math avr: FAIL check ");
  put_hex(check);
  put_string(" operands ");
  put_hex(static_cast<uint32_t>(a));
  put_char(' ');
  put_hex(static_cast<uint32_t>(b));
  put_char(' ');
  put_hex(static_cast<uint32_t>(c));
  put_char('\n');
}

// A signed offset of up to ±spread.
int32_t next_offset(int32_t spread) {
  return static_cast<int32_t>(next_random() % (2ul * static_cast<uint32_t>(spread) + 1)) - spread;
}

// Both controllers on the same inputs for `steps` steps: a setpoint that jumps now and then, a
// measurement that strays from it by up to `spread` (inside the integration zone, across it, or
// saturating the output), resets and extreme inputs.
template <uint8_t PeriodMs>
void compare_run(uint16_t check, uint16_t steps, int32_t spread) {
  Pid<Q16> ref(joint_pid_coefficients(PeriodMs));
  ref.reset(Q16());
  JointPid<PeriodMs> dut;
  dut.reset();
  int32_t r = next_offset(655360);
  int32_t bias = next_offset(spread);
  for (uint16_t k = 0; k < steps && g_failed_check == 0; ++k) {
    const uint16_t e = static_cast<uint16_t>(next_random() % 1000);
    if (e < 5) {
      r = next_offset(655360);
    } else if (e < 10) {
      bias = next_offset(spread);
    } else if (e == 10) {
      ref.reset(Q16::from_raw(next_offset(655360)));
      dut.reset();
    }
    r += next_offset(spread) / 16;
    int32_t y = r - bias + next_offset(spread) / 8;
    if (e == 11) y = static_cast<int32_t>(next_random());
    if (e == 12) r = static_cast<int32_t>(next_random());
    const int32_t out_ref = ref.step(Q16::from_raw(r), Q16::from_raw(y)).raw();
    const int32_t out_dut = dut.step(Q16::from_raw(r), Q16::from_raw(y)).raw();
    if (out_dut != out_ref) fail(check, r, y, out_dut);
    if (dut.integral().raw() != ref.integral().raw()) fail(check + 1, r, y, dut.integral().raw());
  }
}

}  // namespace

int main() {
  UBRR0 = 1;
  UCSR0A = 1 << U2X0;
  UCSR0B = 1 << TXEN0;
  UCSR0C = (1 << UCSZ01) | (1 << UCSZ00);

  for (uint16_t i = 0; i < 30000 && g_failed_check == 0; ++i) {
    const uint16_t k = static_cast<uint16_t>(next_random() & 0x7FFF);
    uint32_t m = next_bits();
    if (m > 0x80000000ul) m &= 0x7FFFFFFFul;
    if (i < 4) m = i < 2 ? 0x80000000ul : 0x7FFFFFFFul;  // the largest magnitudes, k = 0x7FFF
    const uint16_t kk = i < 4 ? 0x7FFF : k;
    const uint32_t p = pd::mul_small_magnitude_avr(kk, m);
    if (p != pd::mul_small_magnitude(kk, m)) fail(1, kk, static_cast<int32_t>(m), p);
  }
  // The conversions, over their domain (|µrad| <= 10^8) and beyond (saturation), as the 64-bit
  // reference computes them on this chip (avr-gcc's 64-bit library).
  for (uint16_t i = 0; i < 20000 && g_failed_check == 0; ++i) {
    int32_t x = static_cast<int32_t>(next_bits());
    if (next_random() & 1) x = -x;
    if (i < 2) x = i == 0 ? 0x7FFFFFFFl : -0x7FFFFFFFl - 1;
    if (fw::urad_to_q24(x) != fw::mul_shift(x, 1125899907, 26)) fail(2, x, fw::urad_to_q24(x), 0);
    if (fw::urad_to_q16(x) != fw::mul_shift(x, 1125899907, 34)) fail(3, x, fw::urad_to_q16(x), 0);
    if (fw::urad_per_s_to_q24_per_ms(x) != fw::mul_shift(x, 1152921505, 36)) {
      fail(4, x, fw::urad_per_s_to_q24_per_ms(x), 0);
    }
    if (fw::mul_shift32(x, 0x7FFFFFFFl, 31) != fw::mul_shift(x, 0x7FFFFFFFl, 31) ||
        fw::mul_shift32(x, -0x7FFFFFFFl - 1, 1) != fw::mul_shift(x, -0x7FFFFFFFl - 1, 1) ||
        fw::mul_shift32(x, x, 32) != fw::mul_shift(x, x, 32) ||
        fw::mul_shift32(x, 12345, 16) != fw::mul_shift(x, 12345, 16)) {
      fail(5, x, 0, 0);
    }
  }
  // The inline 16×16-bit multiply and the pot map on it, against the C products.
  for (uint16_t i = 0; i < 20000 && g_failed_check == 0; ++i) {
    const uint32_t r = next_random();
    const uint16_t a = static_cast<uint16_t>(i < 2 ? 0xFFFF : r);
    const uint16_t b = static_cast<uint16_t>(i < 1 ? 0xFFFF : r >> 16);
    if (fw::mul_u16_avr(a, b) != static_cast<uint32_t>(a) * b) fail(6, a, b, fw::mul_u16_avr(a, b));
    fw::PotScale pot;
    pot.gain_int = static_cast<int16_t>(i < 3 ? -32768 : static_cast<int16_t>(next_random()));
    pot.gain_frac = static_cast<uint16_t>(next_random());
    pot.offset = static_cast<int32_t>(next_random() >> 2);
    const uint16_t filtered = static_cast<uint16_t>(next_random() % 32737);
    const int32_t expected =
        static_cast<int32_t>(pot.gain_int) * filtered +
        static_cast<int32_t>((static_cast<uint32_t>(pot.gain_frac) * filtered + 0x8000u) >> 16) -
        pot.offset;
    if (fw::pot_to_q16(filtered, pot) != expected) fail(7, pot.gain_int, filtered, expected);
  }
  compare_run<1>(10, 20000, 1200);    // inside the integration zone (0.035 rad = 2294) mostly
  compare_run<1>(12, 20000, 6000);    // crossing it
  compare_run<1>(14, 10000, 200000);  // saturated
  compare_run<2>(16, 20000, 1200);
  compare_run<2>(18, 10000, 6000);
  if (g_failed_check == 0) put_string("joint math avr: PASS\n");
  cli();
  sleep_enable();
  sleep_cpu();
}
