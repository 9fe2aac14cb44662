// Shared by the binding files: numpy conversions, Vec3/Box3 casters, the exception types and
// the hooks that run long work off the interpreter's thread.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <fmt/format.h>

#include <worldgen/core/math.h>
#include <worldgen/core/parallel.h>
#include <worldgen/core/progress.h>

namespace nb = nanobind;

namespace nanobind::detail {

// Vec3<T> ⇄ any sequence of three numbers (a tuple back)
template <typename T>
struct type_caster<wg::Vec3<T>> {
  NB_TYPE_CASTER(wg::Vec3<T>, const_name("tuple[float, float, float]"))
  bool from_python(handle src, uint8_t flags, cleanup_list* cleanup) noexcept {
    PyObject* seq = PySequence_Fast(src.ptr(), "");
    if (!seq) {
      PyErr_Clear();
      return false;
    }
    bool ok = PySequence_Fast_GET_SIZE(seq) == 3;
    T v[3] = {};
    for (Py_ssize_t i = 0; ok && i < 3; ++i) {
      make_caster<T> c;
      ok = c.from_python(PySequence_Fast_GET_ITEM(seq, i), flags, cleanup);
      if (ok) v[i] = c.value;
    }
    Py_DECREF(seq);
    if (ok) value = wg::Vec3<T>(v[0], v[1], v[2]);
    return ok;
  }
  static handle from_cpp(const wg::Vec3<T>& v, rv_policy, cleanup_list*) noexcept {
    return nb::make_tuple(v.x, v.y, v.z).release();
  }
};

// Box3<T> ⇄ (min, max)
template <typename T>
struct type_caster<wg::Box3<T>> {
  NB_TYPE_CASTER(wg::Box3<T>, const_name("tuple[tuple[float, float, float], tuple[float, float, float]]"))
  bool from_python(handle src, uint8_t flags, cleanup_list* cleanup) noexcept {
    PyObject* seq = PySequence_Fast(src.ptr(), "");
    if (!seq) {
      PyErr_Clear();
      return false;
    }
    bool ok = PySequence_Fast_GET_SIZE(seq) == 2;
    make_caster<wg::Vec3<T>> lo, hi;
    ok = ok && lo.from_python(PySequence_Fast_GET_ITEM(seq, 0), flags, cleanup) && hi.from_python(PySequence_Fast_GET_ITEM(seq, 1), flags, cleanup);
    Py_DECREF(seq);
    if (ok) value = wg::Box3<T>{lo.value, hi.value};
    return ok;
  }
  static handle from_cpp(const wg::Box3<T>& b, rv_policy, cleanup_list*) noexcept {
    return nb::make_tuple(nb::make_tuple(b.lo.x, b.lo.y, b.lo.z), nb::make_tuple(b.hi.x, b.hi.y, b.hi.z)).release();
  }
};

}  // namespace nanobind::detail

namespace wgpy {

/// @brief A new C-contiguous numpy array owning `values`, of the given shape.
template <typename T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T>&& values, const std::vector<size_t>& shape) {
  auto* owned = new std::vector<T>(std::move(values));
  nb::capsule owner(owned, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::ndarray<nb::numpy, T>(owned->data(), shape.size(), shape.data(), owner);
}
template <typename T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T>&& values, std::initializer_list<size_t> shape) {
  return to_numpy(std::move(values), std::vector<size_t>(shape));
}

/// @brief The shape of an input array, as a vector.
template <typename A>
std::vector<size_t> shape_of(const A& a) {
  std::vector<size_t> s(a.ndim());
  for (size_t i = 0; i < a.ndim(); ++i) s[i] = a.shape(i);
  return s;
}

/// @brief A C-contiguous input array of T on the CPU.
template <typename T>
using In = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;

/// @brief A new array of R shaped like the coordinate arrays (which must share one shape),
/// filled by f(coordinate pointers, out, a, b) over index ranges [a, b) in parallel, the
/// interpreter released.
template <typename R, typename T, typename F>
nb::ndarray<nb::numpy, R> map_points(const char* what, std::initializer_list<const In<T>*> coords, F&& f, size_t grain = 4096) {
  const std::vector<size_t> shape = shape_of(**coords.begin());
  std::vector<const T*> p;
  for (const auto* c : coords) {
    if (shape_of(*c) != shape) throw nb::value_error(fmt::format("{}: the coordinate arrays must have one shape", what).c_str());
    p.push_back(c->data());
  }
  std::vector<R> out((*coords.begin())->size());
  {
    nb::gil_scoped_release release;
    wg::parallel_for(out.size(), grain, [&](size_t a, size_t b) { f(p, out.data(), a, b); });
  }
  return to_numpy(std::move(out), shape);
}

/// @brief Runs `work(progress)` on a worker thread with the interpreter released. This
/// thread waits, and every 50 ms (holding the interpreter) calls `callback(stage, fraction)`
/// with the latest report (and once at the end with the last) and checks for Ctrl-C: Ctrl-C, a callback that raises or one that
/// returns True cancel the work (its hooks ask it to stop: it throws wg::Cancelled), and the
/// Python exception (KeyboardInterrupt for Ctrl-C) is raised here. Worker threads never touch
/// Python objects: the hooks only store the report and read the cancel flag.
template <typename R>
R run_hooked(const nb::object& callback, const std::function<R(const wg::Progress&)>& work) {
  struct State {
    std::mutex m;
    std::condition_variable cv;
    std::string stage;
    double fraction = 0;
    bool fresh = false, done = false;
    std::atomic<bool> cancel{false};
  };
  auto st = std::make_shared<State>();
  wg::Progress progress;
  progress.report = [st](std::string_view stage, double fraction) {
    std::lock_guard lock(st->m);
    st->stage.assign(stage);
    st->fraction = fraction;
    st->fresh = true;
  };
  progress.cancelled = [st] { return st->cancel.load(); };
  std::optional<R> result;
  std::exception_ptr error;
  std::thread worker([&] {
    try {
      result.emplace(work(progress));
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard lock(st->m);
    st->done = true;
    st->cv.notify_all();
  });
  std::optional<nb::python_error> raised;
  for (;;) {
    bool done = false, fresh = false;
    std::string stage;
    double fraction = 0;
    {
      nb::gil_scoped_release release;
      std::unique_lock lock(st->m);
      st->cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return st->done; });
      done = st->done;
      fresh = st->fresh;
      st->fresh = false;
      stage = st->stage;
      fraction = st->fraction;
    }
    if (raised) {
      if (done) break;
      continue;  // cancelled already: wait for the work to stop
    }
    if (!done && PyErr_CheckSignals() != 0) {
      raised.emplace();
      st->cancel = true;
      continue;
    }
    if (fresh && callback.is_valid() && !callback.is_none()) {
      try {
        nb::object r = callback(stage, fraction);
        if (nb::isinstance<nb::bool_>(r) && nb::cast<bool>(r)) {
          st->cancel = true;
        }
      } catch (nb::python_error& e) {
        raised.emplace(std::move(e));
        st->cancel = true;
      }
    }
    if (done) break;  // the last report went to the callback
  }
  {
    nb::gil_scoped_release release;
    worker.join();
  }
  if (raised) throw std::move(*raised);
  if (error) std::rethrow_exception(error);
  return std::move(*result);
}

void bind_errors(nb::module_& m);
void bind_noise(nb::module_& m);
void bind_model(nb::module_& m);
void bind_scene(nb::module_& m);
void bind_render(nb::module_& m);
void bind_sim(nb::module_& m);

}  // namespace wgpy
