#pragma once
// The processor-in-the-loop record format: one ECU input and one ECU output (with the
// diagnostics) per tick, as fixed-size little-endian binary records. Shared by the host
// recorder (embedded/host/pil_record.cpp), the replay program on the target and on the host
// (embedded/app/), and read by embedded/pil_compare.py, so the three cannot disagree.
//
// Doubles are stored as their 8 IEEE-754 bytes (both ends are little-endian: x86-64 and the
// Cortex-M7 in its default endianness), flags and enums as one byte, counts as int32. A
// record is the fields in the order below, zero-padded to its size.
//   input  (kInputBytes):  t_s, wheel_speed_radps[4], speed_mps, grade_rad,
//                          driver_engine_request_Nm, engine_max_torque_Nm, engine_torque_Nm,
//                          engine_speed_rpm (11 doubles), lock_engaged[3] (bytes)
//   output (kOutputBytes): engine_request_Nm, brake_request_Nm[4] (5 doubles), then the
//                          diagnostics' doubles est_omega_radps[4], est_force_N[4],
//                          est_speed_mps, est_accel_mps2, ref_omega_radps[4],
//                          ref_avg_rate_radps2, u_min[5], u_max[5], u_request[5], t_active_s,
//                          act_engine_residual_Nm, act_brake_residual_Nm (38 doubles in all),
//                          qp_iterations (int32), then engine_override, lock_request[3],
//                          phase, abort_reason, controller_status, estimate_held,
//                          ia_locked_model (9 bytes)
// The run starts from a freshly constructed and reset Ecu (the simulator resets it before
// its first tick), so the inputs alone determine every output.

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "difflock/control/ecu_io.hpp"

namespace difflock::pil {

inline constexpr std::size_t kInputBytes = 96;
inline constexpr std::size_t kOutputBytes = 320;
inline constexpr std::size_t kOutputDoubles = 38;

namespace detail {
class Writer {
 public:
  explicit Writer(unsigned char* p) : p_(p) {}
  void f64(double x) noexcept { put(&x, 8); }
  void i32(std::int32_t x) noexcept { put(&x, 4); }
  void u8(std::uint8_t x) noexcept { put(&x, 1); }
  std::size_t size() const noexcept { return n_; }

 private:
  void put(const void* x, std::size_t bytes) noexcept {
    std::memcpy(p_ + n_, x, bytes);
    n_ += bytes;
  }
  unsigned char* p_;
  std::size_t n_ = 0;
};
class Reader {
 public:
  explicit Reader(const unsigned char* p) : p_(p) {}
  double f64() noexcept { return get<double>(); }
  std::uint8_t u8() noexcept { return get<std::uint8_t>(); }

 private:
  template <class T>
  T get() noexcept {
    T x;
    std::memcpy(&x, p_ + n_, sizeof x);
    n_ += sizeof x;
    return x;
  }
  const unsigned char* p_;
  std::size_t n_ = 0;
};
}  // namespace detail

inline void encode_input(const control::EcuInput& in, unsigned char (&rec)[kInputBytes]) noexcept {
  std::memset(rec, 0, sizeof rec);
  detail::Writer w(rec);
  w.f64(in.t_s);
  for (double x : in.wheel_speed_radps)
    w.f64(x);
  w.f64(in.speed_mps);
  w.f64(in.grade_rad);
  w.f64(in.driver_engine_request_Nm);
  w.f64(in.engine_max_torque_Nm);
  w.f64(in.engine_torque_Nm);
  w.f64(in.engine_speed_rpm);
  for (bool b : in.lock_engaged)
    w.u8(b ? 1 : 0);
}

inline control::EcuInput decode_input(const unsigned char (&rec)[kInputBytes]) noexcept {
  detail::Reader r(rec);
  control::EcuInput in;
  in.t_s = r.f64();
  for (double& x : in.wheel_speed_radps)
    x = r.f64();
  in.speed_mps = r.f64();
  in.grade_rad = r.f64();
  in.driver_engine_request_Nm = r.f64();
  in.engine_max_torque_Nm = r.f64();
  in.engine_torque_Nm = r.f64();
  in.engine_speed_rpm = r.f64();
  for (bool& b : in.lock_engaged)
    b = r.u8() != 0;
  return in;
}

inline void encode_output(const control::EcuOutput& o, const control::EcuDiagnostics& d,
                          unsigned char (&rec)[kOutputBytes]) noexcept {
  std::memset(rec, 0, sizeof rec);
  detail::Writer w(rec);
  w.f64(o.engine_request_Nm);
  for (double x : o.brake_request_Nm)
    w.f64(x);
  for (double x : d.est_omega_radps)
    w.f64(x);
  for (double x : d.est_force_N)
    w.f64(x);
  w.f64(d.est_speed_mps);
  w.f64(d.est_accel_mps2);
  for (double x : d.ref_omega_radps)
    w.f64(x);
  w.f64(d.ref_avg_rate_radps2);
  for (double x : d.u_min)
    w.f64(x);
  for (double x : d.u_max)
    w.f64(x);
  for (double x : d.u_request)
    w.f64(x);
  w.f64(d.t_active_s);
  w.f64(d.act_engine_residual_Nm);
  w.f64(d.act_brake_residual_Nm);
  w.i32(d.qp_iterations);
  w.u8(o.engine_override ? 1 : 0);
  for (bool b : o.lock_request)
    w.u8(b ? 1 : 0);
  w.u8(static_cast<std::uint8_t>(o.phase));
  w.u8(static_cast<std::uint8_t>(o.abort_reason));
  w.u8(static_cast<std::uint8_t>(d.controller_status));
  w.u8(d.estimate_held ? 1 : 0);
  w.u8(d.ia_locked_model ? 1 : 0);
}

}  // namespace difflock::pil
