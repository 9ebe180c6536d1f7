// A user's interrupt (Ctrl-C, SIGTERM) inside a long computation of the core.
//
// The core knows nothing of Python: a front end installs a poll (the bindings:
// Python's pending signals), which check_interrupt() calls from the thread that
// installed it, at most every few milliseconds. Once the poll reports a stop,
// a flag is set that every thread sees (the sensitivity runs' workers), and each
// check throws Interrupted until the front end clears it.
#pragma once

#include <functional>
#include <stdexcept>

namespace alexcore {

// Not a SimulationError: the loops that recover from a failed run must let it through.
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted") {}
};

// poll() returns true when the computation should stop. Called only from the
// thread that calls set_interrupt_poll (so it may take that thread's locks).
void set_interrupt_poll(std::function<bool()> poll);

// Throws Interrupted if a stop was requested; cheap enough for an inner loop.
void check_interrupt();

// Request a stop from any thread (tests; a front end without a poll).
void request_interrupt();

// Forget a request, once the Interrupted has reached the front end.
void clear_interrupt();

}  // namespace alexcore
