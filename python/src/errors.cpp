// worldgen.InputError (file, key, message) for every wg::InputError, BudgetError beneath it;
// wg::Cancelled becomes worldgen.Cancelled (Ctrl-C stays KeyboardInterrupt: see run_hooked).
#include "common.h"

#include <worldgen/core/error.h>
#include <worldgen/core/message.h>
#include <worldgen/core/param_error.h>

namespace wgpy {

namespace {

PyObject* g_input_error = nullptr;
PyObject* g_budget_error = nullptr;
PyObject* g_cancelled = nullptr;

void raise(PyObject* type, const char* what, const std::string* file, const std::string* key) {
  // bounded and valid UTF-8 whatever the input was (core/message.h)
  const std::string text = wg::printable(what);
  const char* message = text.c_str();
  const std::string file_text = file ? wg::quote(*file, wg::kMessageMax) : std::string();
  const std::string key_text = key ? wg::quote(*key, wg::kMessageMax) : std::string();
  file = file ? &file_text : nullptr;
  key = key ? &key_text : nullptr;
  nb::object inst = nb::steal(PyObject_CallFunction(type, "s", message));
  if (!inst.is_valid()) return;  // the call's own error stands
  nb::setattr(inst, "message", nb::str(message));
  nb::setattr(inst, "file", file ? nb::object(nb::str(file->c_str())) : nb::none());
  nb::setattr(inst, "key", key ? nb::object(nb::str(key->c_str())) : nb::none());
  PyErr_SetObject(type, inst.ptr());
}

}  // namespace

void bind_errors(nb::module_& m) {
  g_input_error = PyErr_NewExceptionWithDoc("worldgen.InputError",
                                            "Something wrong with what was given: a scene (file, key path and allowed range in the "
                                            "message, and as .file and .key where known), an image, an argument.",
                                            PyExc_ValueError, nullptr);
  g_budget_error = PyErr_NewExceptionWithDoc("worldgen.BudgetError", "The work would exceed world.memory_budget_mib.", g_input_error, nullptr);
  g_cancelled = PyErr_NewExceptionWithDoc("worldgen.Cancelled",
                                          "The progress callback asked the work to stop before it had anything to return.",
                                          PyExc_Exception, nullptr);
  m.attr("Cancelled") = nb::handle(g_cancelled);
  m.attr("InputError") = nb::handle(g_input_error);
  m.attr("BudgetError") = nb::handle(g_budget_error);
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const wg::KeyError& e) {
      raise(g_input_error, e.what(), &e.file(), &e.key());
    } catch (const wg::ParamError& e) {
      raise(g_input_error, e.what(), nullptr, &e.field());
    } catch (const wg::BudgetError& e) {
      raise(g_budget_error, e.what(), nullptr, nullptr);
    } catch (const wg::InputError& e) {
      raise(g_input_error, e.what(), nullptr, nullptr);
    } catch (const wg::Cancelled&) {
      PyErr_SetString(g_cancelled, "cancelled by the progress callback");
    }
  });
}

}  // namespace wgpy
