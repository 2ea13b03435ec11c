// Firmware check: Fixed's AVR multiply (ARMKIT_FIXED_AVR_MULTIPLY, hand-written assembly) gives
// the same bits as the portable 32-bit functions, which the host tests hold to the 64-bit
// reference, and as a 64-bit reference computed here; and a Pid<Q16> run on it gives the host's
// result. Built with avr-g++ 5.4 and run in simavr by the CTest test firmware.fixed_avr_run;
// prints "fixed avr: PASS" on UART0, or the number of the first failed check and its operands.

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "armkit/control/fixed_point.hpp"
#include "armkit/control/pid.hpp"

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
using armkit::PidCoefficients;
using armkit::PidConfig;
using armkit::Q16;
namespace fd = armkit::fixed_detail;

// Operands of every magnitude: a random bit length, random bits and sign, and edge values.
int32_t next_operand() {
  static const int32_t kEdges[] = {0,           1,
                                   -1,          0x7FFF,
                                   0x8000,      -32768L,
                                   0xFFFF,      0x10000,
                                   -0x10000,    0x10001,
                                   0x7FFFFFFFl, -0x7FFFFFFFl - 1,
                                   0x7FFFFFFEl, -0x7FFFFFFFl,
                                   0x40000000l, -0x40000000l,
                                   0xB504,      0xB505};
  const uint32_t r = next_random();
  if ((r & 7) == 0) return kEdges[(r >> 3) % (sizeof kEdges / sizeof kEdges[0])];
  const uint8_t bits = static_cast<uint8_t>((r >> 8) % 32);
  const uint32_t mask = bits == 0 ? 0ul : (0xFFFFFFFFul >> (32 - bits));
  const int32_t v = static_cast<int32_t>(next_random() & mask & 0x7FFFFFFFul);
  return (r & 0x10000) ? -v : v;
}

// The 64-bit reference of the Q16 product: round(a·b / 2^16), ties away from zero, saturated.
int32_t reference_mul(int32_t a, int32_t b) {
  const int64_t p = static_cast<int64_t>(a) * b;
  const uint64_t m = p < 0 ? static_cast<uint64_t>(-p) : static_cast<uint64_t>(p);
  const uint64_t q = (m + 0x8000u) >> 16;
  if (p < 0) return q >= 0x80000000ull ? -0x7FFFFFFFl - 1 : -static_cast<int32_t>(q);
  return q >= 0x7FFFFFFFull ? 0x7FFFFFFFl : static_cast<int32_t>(q);
}

uint16_t g_failed_check;
void fail(uint16_t check, int32_t a, int32_t b, int32_t c) {
  if (g_failed_check != 0) return;
  g_failed_check = check;
  put_string("fixed avr: FAIL check ");
  put_hex(check);
  put_string(" operands ");
  put_hex(static_cast<uint32_t>(a));
  put_char(' ');
  put_hex(static_cast<uint32_t>(b));
  put_char(' ');
  put_hex(static_cast<uint32_t>(c));
  put_char('\n');
}

// A Q16 PID on a first-order plant y += 0.05·(u − y), 300 steps through saturation, the
// integration zone and back: the sum of the outputs' raw values.
constexpr PidConfig pid_config() {
  PidConfig c;
  c.kp = 0.3;
  c.ki = 6.0;
  c.out_min = -0.26;
  c.out_max = 0.26;
  c.integral_limit = 0.07;
  c.integration_zone = 0.035;
  c.antiwindup_gain = 20.0;
  c.dt_s = 0.001;
  return c;
}
// The coefficients by the compiler in both runs (as in the firmware): computed at run time they
// would come from avr-libc's float routines.
constexpr PidCoefficients<Q16> kCoefficients = PidCoefficients<Q16>::from_config(pid_config());
int32_t run_pid(int32_t setpoint_raw) {
  Pid<Q16> pid(kCoefficients);
  pid.reset(Q16(0));
  Q16 y(0);
  int32_t sum = 0;
  for (int16_t k = 0; k < 300; ++k) {
    const Q16 r = Q16::from_raw(k < 150 ? setpoint_raw : setpoint_raw / 4);
    const Q16 u = pid.step(r, y);
    y = y + Q16::from_raw(3277) * (r + u - y);  // 0.05 per step
    sum += u.raw() + pid.integral().raw();
  }
  return sum;
}
// The same run on the host with the 64-bit reference arithmetic (and with the 32-bit path
// forced on). Not compared with a compile-time evaluation: avr-gcc 5.4's constant evaluator
// gets long Pid<Q16> runs wrong (the step-50 output differs from the run-time and host value
// even with ARMKIT_FIXED_NARROW_ARITHMETIC=0), so run-time results are checked instead.
constexpr int32_t kPidOnTheHost = 50537;
volatile int32_t g_setpoint_raw = 20000;

}  // namespace

int main() {
  UBRR0 = 1;
  UCSR0A = 1 << U2X0;
  UCSR0B = 1 << TXEN0;
  UCSR0C = (1 << UCSZ01) | (1 << UCSZ00);

  for (uint16_t i = 0; i < 20000 && g_failed_check == 0; ++i) {
    const int32_t a = next_operand();
    const int32_t b = next_operand();
    const int32_t product = fd::mul_q16_avr(a, b);
    if (product != fd::mul_q16(a, b)) fail(1, a, b, product);
    if (product != reference_mul(a, b)) fail(2, a, b, product);
    if ((Q16::from_raw(a) * Q16::from_raw(b)).raw() != product) fail(3, a, b, product);

    const int64_t sum = static_cast<int64_t>(a) + b;
    const int64_t difference = static_cast<int64_t>(a) - b;
    const int32_t kMax = 0x7FFFFFFFl;
    const int32_t kMin = -kMax - 1;
    if (fd::add_sat_avr(a, b) != (sum > kMax ? kMax : (sum < kMin ? kMin : sum))) fail(7, a, b, 0);
    if (fd::sub_sat_avr(a, b) !=
        (difference > kMax ? kMax : (difference < kMin ? kMin : difference))) {
      fail(8, a, b, 0);
    }
    if (fd::add_sat_avr(a, b) != fd::add_sat(a, b) || fd::sub_sat_avr(a, b) != fd::sub_sat(a, b)) {
      fail(9, a, b, 0);
    }

    const int32_t acc = next_operand();
    const int32_t carry = static_cast<int32_t>(next_random() % 65537ul) - 32768;
    const fd::MacResult m = fd::mac_q16_avr(acc, a, b, carry);
    const int32_t r = m.result;
    const int32_t c = m.carry;
    const fd::MacResult portable = fd::mac_q16(acc, a, b, carry);
    if (portable.ok && (r != portable.result || c != portable.carry)) fail(4, acc, a, b);
    // The 64-bit reference: acc·2^16 + carry + a·b = result·2^16 + carry_out exactly unless
    // saturated, with |carry_out| <= 2^15.
    const int64_t exact = static_cast<int64_t>(acc) * 65536 + carry + static_cast<int64_t>(a) * b;
    const bool saturated = (r == 0x7FFFFFFFl || r == -0x7FFFFFFFl - 1) && c == 0;
    if (!saturated && (static_cast<int64_t>(r) * 65536 + c != exact || c > 32768 || c < -32768)) {
      fail(5, acc, a, b);
    }
  }
  const int32_t pid_sum = run_pid(g_setpoint_raw);
  if (pid_sum != kPidOnTheHost) fail(6, pid_sum, kPidOnTheHost, 0);
  if (g_failed_check == 0) put_string("fixed avr: PASS\n");
  cli();
  sleep_enable();
  sleep_cpu();
}
