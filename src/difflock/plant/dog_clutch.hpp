#pragma once
// Dog clutch of one differential lock (DESIGN.md section 3.6, thesis 2.2, Fig. 2.7).
//
// The sleeve engages only after the speed difference has stayed inside the window
// w_lb < |dw| < w_ub for t_engage (sleeve travel) while the request is held. Below w_lb
// the teeth sit tooth-on-tooth and the request waits; above w_ub the teeth ratchet. Leaving
// the window or dropping the request restarts the timer. Dropping the request of an
// engaged lock releases it at once. The speed difference is the one the controllers use:
// mean wheel speed of branch 0 minus branch 1 (IA: front - rear axle, IW: left - right).

#include <toml++/toml.h>

#include <array>
#include <cstdint>

#include "difflock/common/config.hpp"

namespace difflock::plant {

/// `[clutch]` table.
struct ClutchParams {
  double omega_lb_radps = 0.2;
  double omega_ub_radps = 1.5;
  double t_engage_s = 0.2;
};
ClutchParams clutch_from_config(const ConfigTable& clutch_table);
void to_config(const ClutchParams& p, toml::table& out);

enum class ClutchEventKind : std::uint8_t {
  engaged,         ///< the lock closed (speed difference = the one at engagement)
  released,        ///< the request was dropped while engaged
  tooth_on_tooth,  ///< requested with |dw| <= w_lb: waiting
  too_fast,        ///< requested with |dw| >= w_ub: waiting
};
const char* to_string(ClutchEventKind kind) noexcept;

struct ClutchEvent {
  double t_s = 0.0;
  int diff = 0;  ///< differential index in the layout
  ClutchEventKind kind = ClutchEventKind::engaged;
  double speed_difference_radps = 0.0;
  double shock_energy_J = 0.0;  ///< kinetic energy lost in the impact (engaged only)
};

/// Fixed-capacity event log (no allocation); events past the capacity are counted only.
class ClutchEventLog {
 public:
  static constexpr int kCapacity = 256;
  void push(const ClutchEvent& e) noexcept {
    if (size_ < kCapacity)
      events_[static_cast<std::size_t>(size_++)] = e;
    else
      ++dropped_;
  }
  int size() const noexcept { return size_; }
  int dropped() const noexcept { return dropped_; }
  const ClutchEvent& operator[](int i) const noexcept {
    return events_[static_cast<std::size_t>(i)];
  }
  const ClutchEvent& last() const noexcept { return events_[static_cast<std::size_t>(size_ - 1)]; }
  void clear() noexcept {
    size_ = 0;
    dropped_ = 0;
  }

 private:
  std::array<ClutchEvent, kCapacity> events_{};
  int size_ = 0;
  int dropped_ = 0;
};

enum class ClutchState : std::uint8_t { open, waiting_slow, waiting_fast, in_window, engaged };

class DogClutch {
 public:
  DogClutch() = default;
  explicit DogClutch(const ClutchParams& p) noexcept : p_(p) {}

  /// Advances by dt with the current request and speed difference. Returns +1 when the
  /// lock engages in this step, -1 when it releases, 0 otherwise. Allocation-free.
  int update(bool request, double speed_difference_radps, double dt_s) noexcept;
  /// Forces the state (by hand, or initial condition).
  void set_engaged(bool engaged) noexcept {
    state_ = engaged ? ClutchState::engaged : ClutchState::open;
    timer_s_ = 0.0;
  }
  bool engaged() const noexcept { return state_ == ClutchState::engaged; }
  ClutchState state() const noexcept { return state_; }
  double timer_s() const noexcept { return timer_s_; }
  const ClutchParams& params() const noexcept { return p_; }

 private:
  ClutchParams p_{};
  ClutchState state_ = ClutchState::open;
  double timer_s_ = 0.0;
};

}  // namespace difflock::plant
