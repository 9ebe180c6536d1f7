// Ctrl-C inside the core. The core polls (alexcore/interrupt.hpp) Python's
// pending signals, which Python's handlers see only on the main thread and only
// when asked while C++ runs. A handler's exception (KeyboardInterrupt, or the
// command line's on SIGTERM) is kept, and raised as it was where the core's
// Interrupted reaches Python.
#include "alexcore/interrupt.hpp"
#include "bindings.hpp"

namespace nb = nanobind;

namespace {
// Set and cleared under the GIL. Not a smart pointer: one left at exit must not be
// released after the interpreter is gone.
nb::python_error* pending = nullptr;
}

void bind_interrupt(nb::module_&) {
  // Python runs signal handlers only on its main thread: import the module there.
  alexcore::set_interrupt_poll([] {
    nb::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() == 0) return false;
    delete pending;
    pending = new nb::python_error();
    return true;
  });
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const alexcore::Interrupted&) {
      alexcore::clear_interrupt();
      if (pending) {
        pending->restore();
        delete pending;
        pending = nullptr;
      } else {
        PyErr_SetNone(PyExc_KeyboardInterrupt);  // request_interrupt() without a signal
      }
    }
  });
}
