#include "difflock/plant/layout.hpp"

#include <functional>

#include "difflock/common/error.hpp"

namespace difflock::plant {

int DrivelineLayout::diff_index(const std::string& n) const noexcept {
  for (int k = 0; k < n_diffs(); ++k) {
    if (diffs[static_cast<std::size_t>(k)].name == n) return k;
  }
  return -1;
}

std::vector<std::string> layout_names() {
  return {"4x2", "6x4", "6x6", "8x8"};
}

namespace {

// Builder: shafts are created on demand; wheels are added axle by axle.
struct Builder {
  DrivelineLayout L;
  const TruckParams& p;
  explicit Builder(const TruckParams& truck) : p(truck) {
    L.shaft_inertia_kgm2.push_back(0.0);  // shaft 0: engine inertia added by Plant
  }
  int new_shaft(double J) {
    L.shaft_inertia_kgm2.push_back(J);
    return L.n_shafts++;
  }
  // An axle with an inter-wheel differential fed by shaft `in`.
  void driven_axle(const std::string& diff_name, int in, double offset, bool front_group) {
    Differential d;
    d.name = diff_name;
    d.input_shaft = in;
    d.ratio = p.iw_ratio;
    Axle a;
    a.offset_m = offset;
    a.driven = true;
    a.front_group = front_group;
    const int axle = static_cast<int>(L.axles.size());
    for (int side = 0; side < 2; ++side) {
      const int wheel = L.n_wheels();
      const int s = new_shaft(p.wheel_inertia_kgm2);
      d.output_shaft[side] = s;
      d.branch_wheels[side] = {wheel};
      L.wheel_shaft.push_back(s);
      L.wheel_axle.push_back(axle);
      L.wheel_side.push_back(side);
      (side == 0 ? a.left_wheel : a.right_wheel) = wheel;
    }
    L.axles.push_back(a);
    L.diffs.push_back(d);
  }
  // A differential between two intermediate shafts; returns the index (outputs created).
  int split(const std::string& name, int in, double ratio) {
    Differential d;
    d.name = name;
    d.input_shaft = in;
    d.ratio = ratio;
    d.output_shaft[0] = new_shaft(p.intermediate_shaft_inertia_kgm2);
    d.output_shaft[1] = new_shaft(p.intermediate_shaft_inertia_kgm2);
    L.diffs.push_back(d);
    return L.n_diffs() - 1;
  }
  void undriven_axle(double offset) {
    Axle a;
    a.offset_m = offset;
    a.front_group = true;
    L.axles.push_back(a);
  }
  // Fills branch_wheels of the splitting differentials from their subtrees.
  void finish() {
    std::function<void(int, std::vector<int>&)> collect = [&](int shaft, std::vector<int>& out) {
      for (int w = 0; w < L.n_wheels(); ++w) {
        if (L.wheel_shaft[static_cast<std::size_t>(w)] == shaft) out.push_back(w);
      }
      for (const auto& d : L.diffs) {
        if (d.input_shaft == shaft) {
          collect(d.output_shaft[0], out);
          collect(d.output_shaft[1], out);
        }
      }
    };
    for (auto& d : L.diffs) {
      for (int b = 0; b < 2; ++b) {
        d.branch_wheels[b].clear();
        collect(d.output_shaft[b], d.branch_wheels[b]);
      }
    }
  }
};

}  // namespace

DrivelineLayout make_layout(const std::string& name, const TruckParams& p) {
  Builder b(p);
  b.L.name = name;
  const double wb = p.wheelbase_m, s = p.tandem_spacing_m;
  if (name == "4x2") {
    b.undriven_axle(0.0);
    b.driven_axle("iw", 0, -wb, false);
  } else if (name == "6x4") {
    b.undriven_axle(0.0);
    const int ia = b.split("ia", 0, p.ia_ratio);
    const int f = b.L.diffs[static_cast<std::size_t>(ia)].output_shaft[0];
    const int r = b.L.diffs[static_cast<std::size_t>(ia)].output_shaft[1];
    b.driven_axle("iw_front", f, -wb + 0.5 * s, false);
    b.driven_axle("iw_rear", r, -wb - 0.5 * s, false);
  } else if (name == "6x6") {
    const int tc = b.split("tc", 0, p.transfer_case_ratio);
    const int steer = b.L.diffs[static_cast<std::size_t>(tc)].output_shaft[0];
    const int tandem = b.L.diffs[static_cast<std::size_t>(tc)].output_shaft[1];
    b.driven_axle("iw_steer", steer, 0.0, true);
    const int ia = b.split("ia", tandem, p.ia_ratio);
    const int f = b.L.diffs[static_cast<std::size_t>(ia)].output_shaft[0];
    const int r = b.L.diffs[static_cast<std::size_t>(ia)].output_shaft[1];
    b.driven_axle("iw_front", f, -wb + 0.5 * s, false);
    b.driven_axle("iw_rear", r, -wb - 0.5 * s, false);
  } else if (name == "8x8") {
    const int tc = b.split("tc", 0, p.transfer_case_ratio);
    const int front = b.L.diffs[static_cast<std::size_t>(tc)].output_shaft[0];
    const int rear = b.L.diffs[static_cast<std::size_t>(tc)].output_shaft[1];
    const int iaf = b.split("ia_front", front, p.ia_ratio);
    const int iar = b.split("ia_rear", rear, p.ia_ratio);
    const auto out = [&](int d, int k) {
      return b.L.diffs[static_cast<std::size_t>(d)].output_shaft[k];
    };
    const int s1 = out(iaf, 0), s2 = out(iaf, 1), s3 = out(iar, 0), s4 = out(iar, 1);
    b.driven_axle("iw_1", s1, 0.0, true);
    b.driven_axle("iw_2", s2, -s, true);
    b.driven_axle("iw_3", s3, -0.5 * s - wb + 0.5 * s, false);
    b.driven_axle("iw_4", s4, -0.5 * s - wb - 0.5 * s, false);
  } else {
    std::string known;
    for (const auto& n : layout_names())
      known += (known.empty() ? "" : ", ") + n;
    throw InputError("unknown layout '" + name + "' (known: " + known + ")");
  }
  b.finish();
  return b.L;
}

}  // namespace difflock::plant
