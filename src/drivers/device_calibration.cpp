// The joint calibration on the firmware (device_calibration.hpp).

#include "armkit/drivers/device_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "armkit/core/error.hpp"
#include "armkit/drivers/protocol.hpp"

namespace armkit {

namespace {

constexpr int kJoints = 6;
// The setpoint's speed between the sweep's stops (rad/s): a jump of a stop's width would exceed
// the firmware's following window on a slow servo.
constexpr double kMoveSpeed = 0.5;

// Least squares y = slope·x + intercept from running sums.
struct LineFit {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  void add(double x, double y) {
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    ++n;
  }
  // False when the x values do not spread.
  bool solve(double& slope, double& intercept) const {
    const double den = n * sxx - sx * sx;
    if (!(std::abs(den) > 1e-12 * std::max(1.0, n * sxx))) return false;
    slope = (n * sxy - sx * sy) / den;
    intercept = (sy - slope * sx) / n;
    return true;
  }
};

// One joint's sweep: the fits of the pulse against the angle and, with a reference, of the
// reference's angle against the pot's counts.
struct JointSweep {
  LineFit pulse, pot;
};

// The Q16.16 value of x, or an error naming the joint when it does not fit the firmware's field.
std::int32_t q16(double x, int joint, const char* what) {
  const double v = std::round(x * 65536.0);
  if (!(std::abs(v) < 2147483647.0))
    throw Error("calibrate: joint " + std::to_string(joint) + ": " + what + " out of range");
  return static_cast<std::int32_t>(v);
}

}  // namespace

std::vector<DeviceJointFit> calibrate_device(DeviceDriver& drv,
                                             const DeviceCalibrationSettings& o) {
  if (!(o.range_rad > 0 && o.range_rad <= 170.0 * std::numbers::pi / 180.0) || o.points < 3 ||
      o.points > 50 || !(o.settle_s > 0 && o.settle_s <= 10))
    throw InvalidArgument(
        "calibrate: --range in (0, 170] degrees, --points in 3..50, --settle in (0, 10] s");
  drv.configure();
  drv.activate();
  JointState js;
  if (!drv.read(js)) throw Error(drv.last_error());
  const VecX home = js.position;
  JointCommand cmd;
  cmd.position = home;
  auto hold = [&](double seconds) {
    for (double t = 0; t < seconds; t += 0.01)
      if (!drv.write(cmd, 0.01)) throw Error(drv.last_error());
  };
  // Moves the setpoint to `target` (smoothstep at kMoveSpeed at most), then holds it.
  auto move_and_hold = [&](const VecX& target, double seconds) {
    const VecX from = cmd.position;
    const double move_s = (target - from).cwiseAbs().maxCoeff() / kMoveSpeed;
    for (double t = 0.01; t < move_s; t += 0.01) {
      const double u = t / move_s;
      cmd.position = from + (u * u * (3.0 - 2.0 * u)) * (target - from);
      if (!drv.write(cmd, 0.01)) throw Error(drv.last_error());
    }
    cmd.position = target;
    hold(seconds);
  };
  std::vector<proto::Calibration> cals;
  std::vector<DeviceJointFit> fits;
  for (int j = 0; j < kJoints; ++j) {
    const auto cal_bytes = drv.command(proto::kCalGet, static_cast<std::uint8_t>(j));
    if (!cal_bytes) throw Error(drv.last_error());
    proto::Calibration cal = proto::unpack_calibration(cal_bytes->data());
    DeviceJointFit f;
    f.m_before = cal.pwm_m / 65536.0;
    f.c_before = cal.pwm_c / 65536.0;
    f.adc_k = f.adc_k_before = cal.adc_k / 65536.0;
    f.adc_d = f.adc_d_before = cal.adc_d / 65536.0;
    JointSweep sw;
    const double half = 0.5 * o.range_rad;
    for (int k = 0; k < o.points; ++k) {
      VecX target = home;
      target[j] = home[j] - half + 2.0 * half * k / (o.points - 1);
      move_and_hold(target, o.settle_s);
      if (!drv.read(js)) throw Error(drv.last_error());
      const DeviceStatus st = drv.device_status();
      if (st.mode != proto::kEnabled)
        throw Error("calibrate: the firmware left the enabled mode (fault bits " +
                    std::to_string(st.faults) + ")");
      const double pot = js.position[j];
      const double pulse = drv.last_pulse(j);  // the pulse the firmware commands now
      if (o.reference) {
        const double theta = o.reference(j);
        // The counts the firmware read, back through the line it has (µrad per count).
        sw.pot.add(f.adc_d_before + 1e6 * pot / f.adc_k_before, theta);
        sw.pulse.add(theta, pulse);
      } else {
        sw.pulse.add(pot, pulse);
      }
    }
    if (!sw.pulse.solve(f.m, f.c))
      throw Error("calibrate: joint " + std::to_string(j) + " did not move");
    if (o.reference) {
      double k_rad = 0, b = 0;
      if (!sw.pot.solve(k_rad, b) || !(std::abs(k_rad) > 0))
        throw Error("calibrate: joint " + std::to_string(j) + ": its pot did not change");
      f.adc_k = 1e6 * k_rad;
      f.adc_d = -b / k_rad;
      cal.adc_k = q16(f.adc_k, j, "the pot's scale");
      cal.adc_d = q16(f.adc_d, j, "the pot's zero");
    }
    fits.push_back(f);
    cal.pwm_m = q16(f.m, j, "the pulse's slope");
    cal.pwm_c = q16(f.c, j, "the pulse's offset");
    cals.push_back(cal);
    move_and_hold(home, o.settle_s);
  }
  if (!drv.command(proto::kDisable, 0xFF)) throw Error(drv.last_error());
  for (int j = 0; j < kJoints; ++j) {
    std::uint8_t args[16];
    proto::pack_calibration(cals[static_cast<size_t>(j)], args);
    if (!drv.command(proto::kCalSet, static_cast<std::uint8_t>(j), args))
      throw Error("calibrate: joint " + std::to_string(j) + ": " + drv.last_error());
  }
  if (o.save && !drv.command(proto::kCalSave, 0xFF)) throw Error(drv.last_error());
  drv.deactivate();
  return fits;
}

}  // namespace armkit
