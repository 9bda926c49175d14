// libhydrofiber from C++17: RAII owners for the C handles, exceptions for
// failed calls, a capture-less lambda as the observer. Runs the paper's
// symmetric pair S1 with the Rotne-Prager-Yamakawa mobility and checks that the
// two fibers stay level (Delta Z = 0 by symmetry).
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <hydrofiber.h>

namespace hf {

// Owns a handle of type T and destroys it with the C destructor D(T **).
template <typename T, void (*D)(T **)>
class handle {
 public:
  handle() = default;
  handle(const handle &) = delete;
  handle &operator=(const handle &) = delete;
  handle(handle &&o) noexcept : p_(o.p_) { o.p_ = nullptr; }
  handle &operator=(handle &&o) noexcept {
    if (this != &o) {
      reset();
      p_ = o.p_;
      o.p_ = nullptr;
    }
    return *this;
  }
  ~handle() { reset(); }
  void reset() { D(&p_); }  // sets p_ to NULL, accepts NULL
  T *get() const { return p_; }
  T **out() {  // for hf_*_create(&p)
    reset();
    return &p_;
  }

 private:
  T *p_ = nullptr;
};

using system = handle<hf_system, hf_system_destroy>;
using mobility = handle<hf_mobility, hf_mobility_destroy>;
using stepper = handle<hf_stepper, hf_stepper_destroy>;

// Throws with the handle's message when a call failed.
struct error : std::runtime_error {
  int status;
  error(int s, const std::string &what) : std::runtime_error(what), status(s) {}
};
template <typename T, int (*LastError)(const T *, const char **)>
void check(int rc, const T *h, const char *call) {
  if (rc == HF_OK) return;
  const char *msg = nullptr;
  if (h != nullptr) LastError(h, &msg);
  throw error(rc, std::string(call) + ": " + hf_strerror(rc) + (msg ? std::string(": ") + msg : ""));
}
inline void check(int rc, std::nullptr_t, const char *call) {  // no handle to ask (create calls)
  if (rc != HF_OK) throw error(rc, std::string(call) + ": " + hf_strerror(rc));
}
inline void check(int rc, const hf_system *s, const char *call) { check<hf_system, hf_system_last_error>(rc, s, call); }
inline void check(int rc, const hf_stepper *s, const char *call) { check<hf_stepper, hf_stepper_last_error>(rc, s, call); }

}  // namespace hf

struct sample {
  double t, zc1, zc2, dZ;
};

int main() {
  try {
    const double pi = 3.14159265358979323846, deg = pi / 180;
    hf::system sys;
    hf::check(hf_system_create(sys.out()), nullptr, "hf_system_create");
    const double c1[3] = {0, 0, 0}, c2[3] = {0, -4, 0}, g[3] = {0, 0, -0.25};
    hf::check(hf_system_add_straight_fiber(sys.get(), c1, 110 * deg, 0, 4, 1.01), sys.get(), "fiber 1");
    hf::check(hf_system_add_straight_fiber(sys.get(), c2, 110 * deg, 0, 4, 1.01), sys.get(), "fiber 2");
    hf::check(hf_system_add_fene(sys.get(), 14.544, 1.01, 0.01), sys.get(), "fene");
    hf::check(hf_system_add_bending(sys.get(), 0.91809, 1.01), sys.get(), "bending");
    hf::check(hf_system_add_constant_force(sys.get(), g), sys.get(), "gravity");
    // an error on purpose: the exception carries the library's message
    try {
      hf::check(hf_system_set_radius(sys.get(), -1.0), sys.get(), "hf_system_set_radius(-1)");
      std::fprintf(stderr, "a negative radius was accepted\n");
      return 1;
    } catch (const hf::error &e) {
      std::printf("expected error: %s\n", e.what());
    }

    hf::mobility mob;
    hf::check(hf_mobility_create(mob.out(), "rp", hf_system_radius(sys.get()), hf_system_viscosity(sys.get())),
              nullptr, "hf_mobility_create");
    hf::stepper st;
    hf::check(hf_stepper_create(st.out(), "dopri5", sys.get(), mob.get()), nullptr, "hf_stepper_create");
    hf::check(hf_stepper_set_tolerances(st.get(), 1e-8, 1e-10), st.get(), "tolerances");

    std::vector<sample> samples;
    auto observer = [](const hf_system *s, double t, size_t, void *ud) -> int {
      double a[3], b[3], dH, dZ;
      if (hf_fiber_centre(s, 0, a) || hf_fiber_centre(s, 1, b) || hf_pair_separation(s, 0, 1, &dH, &dZ, nullptr))
        return -1;
      static_cast<std::vector<sample> *>(ud)->push_back({t, a[2], b[2], dZ});
      return 0;
    };
    double t = 0;
    hf::check(hf_stepper_integrate(st.get(), &t, 10.0, 2.0, observer, &samples), st.get(), "hf_stepper_integrate");

    double worst = 0;
    for (const sample &s : samples) {
      std::printf("t = %4.1f  zc1 = %.12f  zc2 = %.12f  dZ = %+.3e\n", s.t, s.zc1, s.zc2, s.dZ);
      worst = std::fmax(worst, std::fabs(s.dZ));
    }
    std::printf("libhydrofiber %s from C++: %zu steps, %zu outputs, max |dZ| = %.3g\n", hf_version_string(),
                hf_stepper_num_steps(st.get()), samples.size(), worst);
    const bool ok = samples.size() == 6 && samples.back().zc1 < -0.3 && worst < 1e-9;
    return ok ? 0 : 1;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
