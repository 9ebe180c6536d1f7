// simulate(): the constrained DAE on SUNDIALS IDAS, in stages as MuJoCo
// splits its pipeline. Each stage is one function below, in the order
// simulate() calls them:
//   check_request          the request, before any work
//   set_up_integrator      initial vectors, error weights, our Jacobian and LU
//   stop_schedule          the input kinks IDAS stops on
//   tune_corrector         Newton's iterations, matrix refresh, convergence
//   set_up_sensitivities   IDAS' forward sensitivities
//   solve_to               one output interval, through the stops in it
//   throw_failure, check_progress   a failed or runaway step, named
//   record_output          states, multipliers, sensitivities, drift
//   integrator_statistics  IDAS' counts
// IdaRun is what the callbacks see, Ida owns the SUNDIALS objects.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>

#include <idas/idas.h>
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_newton.h>

#include "alexcore/algorithms.hpp"
#include "alexcore/dae.hpp"
#include "alexcore/eigen_linear_solver.hpp"
#include "alexcore/interrupt.hpp"
#include "alexcore/parameter_check.hpp"

namespace alexcore {

namespace {

// The sensitivity corrector's convergence test. The sensitivity equations are
// linear and kept out of the error test, so a first correction already
// within their tolerances (WRMS norm <= 1) is accepted as it is; a larger one
// is iterated as IDAS would (its rate test, to the Newton tolerance). It saves
// time at unchanged accuracy (docs/estimation.md).
struct SensitivityCorrectorTest {
  double first_norm = 0.0;
};
int sensitivity_convergence_test(SUNNonlinearSolver nls, N_Vector, N_Vector delta, sunrealtype tol, N_Vector ewt,
                                 void* data) {
  auto* test = static_cast<SensitivityCorrectorTest*>(data);
  const double norm = N_VWrmsNorm(delta, ewt);
  int m = 0;
  SUNNonlinSolGetCurIter(nls, &m);
  if (m == 0) {
    test->first_norm = norm;
    return norm <= 1.0 ? SUN_NLS_SUCCESS : SUN_NLS_CONTINUE;
  }
  const double rate = std::pow(norm / test->first_norm, 1.0 / m);
  if (rate > 0.9) return SUN_NLS_CONV_RECVR;
  return rate / (1.0 - rate) * norm <= tol ? SUN_NLS_SUCCESS : SUN_NLS_CONTINUE;
}

struct IdaRun {
  DaeWorkspace ws;
  std::vector<int> sensitivity_parameters;
  std::vector<double> sensitivity_steps;
  std::string last_error, callback_error;
  bool out_of_time = false, interrupted = false;
  SensitivityCorrectorTest sensitivity_test;
  void* mem = nullptr;  // for the error weights and step size the Jacobian needs
  N_Vector ewt = nullptr;
  IterationMatrix iteration_matrix;
  IdaRun(const System& s, const VectorX& p, const InputTable& in, IterationMatrix m) : ws(s, p, in), iteration_matrix(m) {}
};

int residual_fn(sunrealtype t, N_Vector y, N_Vector yp, N_Vector r, void* user) {
  auto* run = static_cast<IdaRun*>(user);
  DaeWorkspace& ws = run->ws;
  if (ws.has_deadline && (ws.evals & 255) == 0 && std::chrono::steady_clock::now() > ws.deadline) {
    run->out_of_time = true;
    return -1;
  }
  try {
    check_interrupt();
  } catch (const Interrupted&) {  // IDAS is C: the exception may not cross it
    run->interrupted = true;
    return -1;
  }
  try {
    return dae_residual(ws, t, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), N_VGetArrayPointer(r)) ? 0 : 1;
  } catch (const std::exception& e) {  // e.g. a user constraint callback failing
    run->callback_error = e.what();
    return -1;
  }
}

int sensitivity_residual_fn(int ns, sunrealtype t, N_Vector y, N_Vector yp, N_Vector r, N_Vector* yS, N_Vector* ypS,
                            N_Vector* rS, void* user, N_Vector, N_Vector, N_Vector) {
  auto* run = static_cast<IdaRun*>(user);
  std::vector<const double*> s(ns), sp(ns);
  std::vector<double*> out(ns);
  for (int k = 0; k < ns; ++k) {
    s[k] = N_VGetArrayPointer(yS[k]);
    sp[k] = N_VGetArrayPointer(ypS[k]);
    out[k] = N_VGetArrayPointer(rS[k]);
  }
  try {
    const bool ok = dae_sensitivity_residual(run->ws, t, N_VGetArrayPointer(y), N_VGetArrayPointer(yp),
                                             N_VGetArrayPointer(r), run->sensitivity_parameters,
                                             run->sensitivity_steps, s.data(), sp.data(), out.data());
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    run->callback_error = e.what();
    return -1;
  }
}

#ifndef NDEBUG
// Debug builds: the analytic iteration matrix against the difference quotients
// of the whole residual, entry by entry (the quotients' own error allowed).
void check_against_differences(IdaRun& run, double t, double cj, double h, N_Vector y, N_Vector yp, N_Vector r,
                               const double* J) {
  const DaeLayout& L = run.ws.layout;
  const int N = L.size();
  MatrixX reference(N, N);
  const long evals = run.ws.evals;  // the check's residuals are not the run's
  const bool ok = dae_jacobian(run.ws, t, cj, h, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), N_VGetArrayPointer(r),
                               N_VGetArrayPointer(run.ewt), reference.data());
  run.ws.evals = evals;
  if (!ok) return;
  const Eigen::Map<const MatrixX> analytic(J, N, N);
  const VectorX row_scale = reference.cwiseAbs().rowwise().maxCoeff().array() + 1.0;
  Eigen::Index i, j;
  const double worst = ((analytic - reference).cwiseAbs().array().colwise() / row_scale.array()).maxCoeff(&i, &j);
  if (worst > 1e-3) {
    std::ostringstream m;
    m << "at t = " << t << " s the analytic iteration matrix disagrees with the difference quotients: d(equation of "
      << dae_variable_name(run.ws.sys, L, static_cast<int>(i)) << ")/d(" << dae_variable_name(run.ws.sys, L, static_cast<int>(j))
      << ") is " << analytic(i, j) << " against " << reference(i, j);
    throw SimulationError(m.str());
  }
}
#endif

int jacobian_fn(sunrealtype t, sunrealtype cj, N_Vector y, N_Vector yp, N_Vector r, SUNMatrix J, void* user,
                N_Vector, N_Vector, N_Vector) {
  auto* run = static_cast<IdaRun*>(user);
  sunrealtype h = 0.0;
  IDAGetCurrentStep(run->mem, &h);
  IDAGetErrWeights(run->mem, run->ewt);
  try {
    const bool ok = run->iteration_matrix == IterationMatrix::Analytic
                        ? dae_jacobian_analytic(run->ws, t, cj, h, N_VGetArrayPointer(y), N_VGetArrayPointer(yp),
                                                N_VGetArrayPointer(run->ewt), SUNDenseMatrix_Data(J))
                        : dae_jacobian(run->ws, t, cj, h, N_VGetArrayPointer(y), N_VGetArrayPointer(yp),
                                       N_VGetArrayPointer(r), N_VGetArrayPointer(run->ewt), SUNDenseMatrix_Data(J));
#ifndef NDEBUG
    if (ok && run->iteration_matrix == IterationMatrix::Analytic)
      check_against_differences(*run, t, cj, h, y, yp, r, SUNDenseMatrix_Data(J));
#endif
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    run->callback_error = e.what();
    return -1;
  }
}

void error_fn(int, const char* module, const char* function, char* msg, void* user) {
  auto* run = static_cast<IdaRun*>(user);
  run->last_error = std::string(module) + "/" + function + ": " + msg;
}

// SUNDIALS objects, freed in reverse order of creation.
struct Ida {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, yp = nullptr, atol = nullptr, id = nullptr, ewt = nullptr;
  N_Vector *yS = nullptr, *ypS = nullptr, *atolS = nullptr;
  int ns = 0;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  SUNNonlinearSolver sensitivity_nls = nullptr;
  void* mem = nullptr;
  ~Ida() {
    if (mem) IDAFree(&mem);
    if (sensitivity_nls) SUNNonlinSolFree(sensitivity_nls);
    if (yS) N_VDestroyVectorArray(yS, ns);
    if (ypS) N_VDestroyVectorArray(ypS, ns);
    if (atolS) N_VDestroyVectorArray(atolS, ns);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    for (N_Vector v : {y, yp, atol, id, ewt})
      if (v) N_VDestroy(v);
    if (ctx) SUNContext_Free(&ctx);
  }
};

void check_flag(int flag, const char* what) {
  if (flag < 0) throw SimulationError(std::string("SUNDIALS setup failed in ") + what);
}

void check_request(const System& sys, const VectorX& params, const InputTable& inputs, const VectorX& t_out,
                   const SimulationOptions& opt, const SensitivityRequest* sensitivity) {
  inputs.check();
  check_parameter_values(sys, params);
  if (t_out.size() < 1) throw ModelError("simulate: no output times");
  for (int k = 1; k < t_out.size(); ++k)
    if (!(t_out[k] > t_out[k - 1])) throw ModelError("simulate: output times must be strictly increasing");
  if (!(opt.rtol > 0) || !(opt.atol_q > 0) || !(opt.atol_v > 0)) throw ModelError("simulate: tolerances must be positive");
  if (!(opt.initial_step >= 0.0 && std::isfinite(opt.initial_step)))
    throw ModelError("simulate: initial_step must be finite and >= 0 (0: IDAS' estimate)");
  if (!sensitivity) return;
  for (int i : sensitivity->parameters)
    if (i < 0 || i >= params.size()) throw ModelError("simulate: sensitivity parameter index out of range");
  if (!sensitivity->initial.empty() && sensitivity->initial.size() != sensitivity->parameters.size())
    throw ModelError("simulate: one initial sensitivity per parameter expected");
  if (!sensitivity->scales.empty() && sensitivity->scales.size() != sensitivity->parameters.size())
    throw ModelError("simulate: one sensitivity scale per parameter expected");
  for (double s : sensitivity->scales)
    if (!(std::isfinite(s) && s > 0.0)) throw ModelError("simulate: sensitivity scales must be positive and finite");
}

void set_deadline(DaeWorkspace& ws, std::chrono::steady_clock::time_point wall0, double max_wall_s) {
  if (!(max_wall_s > 0)) return;
  ws.has_deadline = true;
  ws.deadline = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(max_wall_s));
}

// y and y' of the DAE at t0: x0 made consistent, the multipliers that go with it.
void initial_vectors(const System& sys, const DaeLayout& L, const VectorX& params, const InputTable& inputs,
                     double t0, const State& x0, Eigen::Ref<VectorX> y, Eigen::Ref<VectorX> yp) {
  const ConsistentState cs = consistent_state(sys, params, inputs, t0, x0.q, x0.v, x0.z);
  y.setZero();
  yp.setZero();
  y.head(L.nq) = cs.q;
  y.segment(L.iv(), L.nv) = cs.v;
  y.segment(L.iz(), L.nz) = cs.z;
  y.segment(L.ilambda(), L.nc) = cs.lambda;
  tangent_apply(sys.model, cs.q, cs.v, yp.head(L.nq));
  yp.segment(L.iv(), L.nv) = cs.vdot;
  yp.segment(L.iz(), L.nz) = cs.zdot;
}

// IDAS on the DAE from x0 at t0: the consistent initial vectors, the error
// weights and which variables are algebraic, our iteration matrix and LU, the
// step limits.
void set_up_integrator(const System& sys, const VectorX& params, const InputTable& inputs, const State& x0,
                       double t0, const SimulationOptions& opt, IdaRun& run, Ida& ida) {
  const DaeLayout& L = run.ws.layout;
  const int N = L.size();
  check_flag(SUNContext_Create(nullptr, &ida.ctx), "SUNContext_Create");
  ida.y = N_VNew_Serial(N, ida.ctx);
  ida.yp = N_VNew_Serial(N, ida.ctx);
  ida.atol = N_VNew_Serial(N, ida.ctx);
  ida.id = N_VNew_Serial(N, ida.ctx);
  ida.ewt = N_VNew_Serial(N, ida.ctx);
  Eigen::Map<VectorX> y(N_VGetArrayPointer(ida.y), N), yp(N_VGetArrayPointer(ida.yp), N);
  Eigen::Map<VectorX> atol(N_VGetArrayPointer(ida.atol), N), id(N_VGetArrayPointer(ida.id), N);
  initial_vectors(sys, L, params, inputs, t0, x0, y, yp);
  atol.head(L.nq).setConstant(opt.atol_q);
  atol.segment(L.iv(), L.nv).setConstant(opt.atol_v);
  atol.segment(L.iz(), L.nz).setConstant(opt.atol_q);
  // Algebraic variables are excluded from the error test; their weights only
  // set how far Newton converges. Tighter weights on mu do not lower the
  // drift and cost time (docs/dae.md).
  atol.segment(L.ilambda(), L.nc).setConstant(1e-3);
  atol.tail(N - L.imu()).setConstant(1.0);
  id.head(L.ilambda()).setConstant(1.0);
  id.tail(N - L.ilambda()).setZero();

  ida.mem = IDACreate(ida.ctx);
  if (!ida.mem) throw SimulationError("IDACreate failed");
  check_flag(IDAInit(ida.mem, residual_fn, t0, ida.y, ida.yp), "IDAInit");
  check_flag(IDASetErrHandlerFn(ida.mem, error_fn, &run), "IDASetErrHandlerFn");
  check_flag(IDASetUserData(ida.mem, &run), "IDASetUserData");
  check_flag(IDASVtolerances(ida.mem, opt.rtol, ida.atol), "IDASVtolerances");
  ida.A = SUNDenseMatrix(N, N, ida.ctx);
  ida.LS = eigen_dense_linear_solver(ida.ctx, N);
  check_flag(IDASetLinearSolver(ida.mem, ida.LS, ida.A), "IDASetLinearSolver");
  run.mem = ida.mem;
  run.ewt = ida.ewt;
  check_flag(IDASetJacFn(ida.mem, jacobian_fn), "IDASetJacFn");
  check_flag(IDASetId(ida.mem, ida.id), "IDASetId");
  check_flag(IDASetSuppressAlg(ida.mem, SUNTRUE), "IDASetSuppressAlg");
  check_flag(IDASetMaxNumSteps(ida.mem, opt.max_steps), "IDASetMaxNumSteps");
  if (opt.max_step > 0) check_flag(IDASetMaxStep(ida.mem, opt.max_step), "IDASetMaxStep");
  if (opt.initial_step > 0) check_flag(IDASetInitStep(ida.mem, opt.initial_step), "IDASetInitStep");
}

// From a steady state the integrator would grow its step past an input
// change it has not seen yet; it stops on every kink of the inputs instead
// (of the delayed commands too) and is free to take long steps between.
struct StopSchedule {
  std::vector<double> times;  // ascending: the kinks inside (t0, t_end), then t_end
  size_t next = 0;            // the stop IDAS is set to
};

StopSchedule stop_schedule(const System& sys, const VectorX& params, const InputTable& inputs, const VectorX& t_out) {
  StopSchedule s;
  s.times = inputs.kinks();
  const double t_end = t_out[t_out.size() - 1];
  const double delay = sys.actuator ? sys.actuator->delay(params) : 0.0;
  if (delay > 0) {
    const size_t n = s.times.size();
    for (size_t i = 0; i < n; ++i) s.times.push_back(s.times[i] + delay);
    std::sort(s.times.begin(), s.times.end());
  }
  s.times.erase(std::remove_if(s.times.begin(), s.times.end(),
                               [&](double x) { return x <= t_out[0] || x >= t_end; }),
                s.times.end());
  s.times.push_back(t_end);
  return s;
}

// Newton's corrector, tuned on ALEX (the measurements: docs/dae.md,
// docs/estimation.md).
void tune_corrector(void* mem, const SimulationOptions& opt, size_t n_sensitivities) {
  // More Newton iterations and fewer iteration-matrix updates per change of
  // the step size save residual evaluations. Not so with many sensitivities,
  // where every corrector iteration costs a residual per sensitivity more:
  // their runs refresh the matrix on a 1 % change of cj, from 6 on.
  check_flag(IDASetMaxNonlinIters(mem, 8), "IDASetMaxNonlinIters");
  check_flag(IDASetDeltaCjLSetup(mem, n_sensitivities >= 6 ? 0.01 : 0.5), "IDASetDeltaCjLSetup");
  // Newton converged 30x tighter than IDA's default (0.33): the error test no
  // longer sees Newton's leftovers, so it fails less and steps are longer.
  // Newton's target is rtol x coefficient, which must stay above the
  // round-off floor of the ill-conditioned iteration matrix (~1e-9), so the
  // coefficient grows back to 0.33 for tight tolerances.
  const double newton = opt.newton_coefficient > 0 ? opt.newton_coefficient
                                                   : std::clamp(1e-9 / opt.rtol, 0.01, 0.33);
  check_flag(IDASetNonlinConvCoef(mem, newton), "IDASetNonlinConvCoef");
}

// The sensitivity residual's difference step, relative to the parameter's
// scale: 1e-7 drowned in round-off, 1e-4 leaves a truncation error of ~1e-4
// relative (docs/estimation.md).
constexpr double kSensitivityStep = 1e-4;
constexpr double kSensitivityAtolFactor = 100.0;

// Initial sensitivities: central differences of the consistent initial
// vectors along (e_k, d x0 / d p_k). Cheap (no integration), and consistent
// to the difference error (~1e-12) with the linearised constraints.
void initial_sensitivities(const System& sys, const DaeLayout& L, const VectorX& params, const InputTable& inputs,
                           double t0, const State& x0, const SensitivityRequest& req, Ida& ida) {
  const int N = L.size();
  VectorX yplus(N), ypplus(N), yminus(N), ypminus(N);
  for (int k = 0; k < ida.ns; ++k) {
    const int i = req.parameters[k];
    const double h = 1e-6 * req.scale(params, k);
    auto at = [&](double s, VectorX& y, VectorX& yp) {
      VectorX p = params;
      p[i] += s;
      State x = x0;
      if (!req.initial.empty()) {
        const State& d = req.initial[k];
        // Back onto the unit quaternions: a large dq0/dp (a trim that turns fast with p) leaves
        // them by (s |dq|)^2 / 2, the same for +s and -s, so the central difference keeps it out.
        if (d.q.size()) x.q = normalize(sys.model, x.q + s * d.q);
        if (d.v.size()) x.v += s * d.v;
        if (d.z.size() && x.z.size()) x.z += s * d.z;
      }
      initial_vectors(sys, L, p, inputs, t0, x, y, yp);
    };
    at(h, yplus, ypplus);
    at(-h, yminus, ypminus);
    Eigen::Map<VectorX>(N_VGetArrayPointer(ida.yS[k]), N) = (yplus - yminus) / (2.0 * h);
    Eigen::Map<VectorX>(N_VGetArrayPointer(ida.ypS[k]), N) = (ypplus - ypminus) / (2.0 * h);
  }
}

// IDAS' forward sensitivities for ida.ns > 0 parameters: the staggered
// corrector with our residuals and convergence test, out of the error test
// (the steps stay the nominal run's).
void set_up_sensitivities(const System& sys, const VectorX& params, const InputTable& inputs, const State& x0,
                          double t0, const SimulationOptions& opt, const SensitivityRequest& req, IdaRun& run,
                          Ida& ida) {
  ida.yS = N_VCloneVectorArray(ida.ns, ida.y);
  ida.ypS = N_VCloneVectorArray(ida.ns, ida.y);
  initial_sensitivities(sys, run.ws.layout, params, inputs, t0, x0, req, ida);
  run.sensitivity_parameters = req.parameters;
  std::vector<double> pbar;
  for (int k = 0; k < ida.ns; ++k) {
    pbar.push_back(req.scale(params, k));
    run.sensitivity_steps.push_back(kSensitivityStep * pbar.back());
  }
  check_flag(IDASensInit(ida.mem, ida.ns, IDA_STAGGERED, sensitivity_residual_fn, ida.yS, ida.ypS), "IDASensInit");
  check_flag(IDASetSensParams(ida.mem, nullptr, pbar.data(), run.sensitivity_parameters.data()), "IDASetSensParams");
  // The sensitivities' absolute tolerances (which only steer their
  // corrector: they are out of the error test) are the states' scaled by
  // the parameter, and 100 times looser: with the states' own (IDAS' "EE"
  // tolerances) the corrector's target lay below the round-off of the
  // difference quotients and IDAS failed at hmin (docs/estimation.md).
  ida.atolS = N_VCloneVectorArray(ida.ns, ida.y);
  for (int k = 0; k < ida.ns; ++k) N_VScale(kSensitivityAtolFactor / pbar[k], ida.atol, ida.atolS[k]);
  check_flag(IDASensSVtolerances(ida.mem, opt.rtol, ida.atolS), "IDASensSVtolerances");
  check_flag(IDASetSensErrCon(ida.mem, SUNFALSE), "IDASetSensErrCon");
  ida.sensitivity_nls = SUNNonlinSol_NewtonSens(ida.ns, ida.y, ida.ctx);
  if (!ida.sensitivity_nls) throw SimulationError("SUNNonlinSol_NewtonSens failed");
  check_flag(IDASetNonlinearSolverSensStg(ida.mem, ida.sensitivity_nls), "IDASetNonlinearSolverSensStg");
  check_flag(SUNNonlinSolSetConvTestFn(ida.sensitivity_nls, sensitivity_convergence_test, &run.sensitivity_test),
             "SUNNonlinSolSetConvTestFn");
  // At most 3 corrector iterations (attaching the solver above resets the
  // limit to IDAS' 4), not the states' 8: a slow corrector then fails early
  // and IDAS retries with a fresh iteration matrix; faster at the same
  // sensitivities (docs/estimation.md).
  check_flag(IDASetSensMaxNonlinIters(ida.mem, 3), "IDASetSensMaxNonlinIters");
}

// IDAS from the last output to t, stopping at each scheduled stop on the way
// and setting the next; returns IDASolve's last flag, tret where it ended.
int solve_to(Ida& ida, StopSchedule& stops, double t, sunrealtype& tret) {
  int flag = IDA_SUCCESS;
  for (;;) {
    flag = IDASolve(ida.mem, t, &tret, ida.y, ida.yp, IDA_NORMAL);
    if (flag != IDA_TSTOP_RETURN) break;
    while (stops.next + 1 < stops.times.size() && stops.times[stops.next] <= tret) ++stops.next;
    check_flag(IDASetStopTime(ida.mem, stops.times[stops.next]), "IDASetStopTime");
    if (tret >= t) break;
  }
  return flag;
}

// What a failure at q says of the system: where the constraint Jacobian loses
// rank, the constraint of that row; otherwise nothing.
std::string describe_failure(const System& sys, DaeWorkspace& ws, const VectorX& q) {
  std::ostringstream out;
  Data data(sys.model);
  forward_kinematics(sys.model, data, q);
  if (ws.layout.nc > 0) {
    MatrixX G;
    constraint_jacobian(sys, data, q, G);
    Eigen::JacobiSVD<MatrixX> svd(G);
    const VectorX s = svd.singularValues();
    if (s.size() > 0 && s[s.size() - 1] < 1e-8 * s[0]) {
      Eigen::Index k = 0;
      svd.matrixU().col(s.size() - 1).cwiseAbs().maxCoeff(&k);
      out << "; the constraint Jacobian is singular there (constraint '"
          << constraint_row_name(sys, static_cast<int>(k)) << "' loses rank)";
      return out.str();
    }
  }
  return out.str();
}

// A failed IDASolve (flag < 0) as the error a user reads: an interrupt, the
// budget that ran out, the callback that failed, or SUNDIALS' reason.
[[noreturn]] void throw_failure(int flag, sunrealtype tret, const System& sys, const SimulationOptions& opt,
                                IdaRun& run, Ida& ida) {
  if (run.interrupted) throw Interrupted();
  sunrealtype tcur = tret;
  IDAGetCurrentTime(ida.mem, &tcur);
  std::ostringstream msg;
  if (run.out_of_time)
    msg << "simulation stopped at t = " << tcur << " s: wall-clock budget of " << opt.max_wall_s << " s exhausted";
  else if (flag == IDA_TOO_MUCH_WORK)
    msg << "simulation stopped at t = " << tcur << " s: step budget of " << opt.max_steps << " steps exhausted";
  else if (!run.callback_error.empty())
    msg << "simulation stopped at t = " << tcur << " s: a callback failed: " << run.callback_error;
  else  // IDAGetReturnFlagName mallocs the name it returns
    msg << "integration failed at t = " << tcur << " s ("
        << std::unique_ptr<char, void (*)(void*)>(IDAGetReturnFlagName(flag), std::free).get() << "): " << run.last_error
        << describe_failure(sys, run.ws, Eigen::Map<const VectorX>(N_VGetArrayPointer(ida.y), run.ws.layout.nq));
  throw SimulationError(msg.str());
}

// After a successful IDASolve: the step budget over the whole run (IDAS'
// max_steps counts within one IDASolve call) and a finite state.
void check_progress(const Ida& ida, sunrealtype tret, const SimulationOptions& opt) {
  long steps_so_far = 0;
  IDAGetNumSteps(ida.mem, &steps_so_far);
  if (steps_so_far > opt.max_steps) {
    std::ostringstream msg;
    msg << "simulation stopped at t = " << tret << " s: step budget of " << opt.max_steps << " steps exhausted";
    throw SimulationError(msg.str());
  }
  if (!Eigen::Map<const VectorX>(N_VGetArrayPointer(ida.y), N_VGetLength(ida.y)).allFinite()) {
    std::ostringstream msg;
    msg << "integration diverged at t = " << tret << " s (state not finite)";
    throw SimulationError(msg.str());
  }
}

// The trajectory being filled, sized for every output, and the kinematics
// workspace the drift is measured with.
struct Recorder {
  const System& sys;
  const DaeLayout& L;
  Trajectory tr;
  Data data;
  VectorX g;
  Recorder(const System& s, const DaeLayout& layout, const VectorX& t_out, int ns) : sys(s), L(layout), data(s.model) {
    const int n_out = static_cast<int>(t_out.size());
    tr.t = t_out;
    tr.q.resize(n_out, L.nq);
    tr.v.resize(n_out, L.nv);
    tr.vdot.resize(n_out, L.nv);
    tr.z.resize(n_out, L.nz);
    tr.lambda.resize(n_out, L.nc);
    tr.sensitivities.resize(ns);
    for (TrajectorySensitivity& d : tr.sensitivities) {
      d.q.resize(n_out, L.nq);
      d.v.resize(n_out, L.nv);
      d.vdot.resize(n_out, L.nv);
    }
  }
};

// Output k: IDAS' y, y' (and its sensitivities, which for k > 0 are fetched
// at the output time) into the trajectory, and the constraint drift there.
void record_output(Recorder& rec, Ida& ida, int k) {
  const DaeLayout& L = rec.L;
  const int N = L.size();
  Trajectory& tr = rec.tr;
  if (ida.ns > 0) {
    if (k > 0) {
      sunrealtype tret = 0.0;
      check_flag(IDAGetSens(ida.mem, &tret, ida.yS), "IDAGetSens");
      check_flag(IDAGetSensDky(ida.mem, tr.t[k], 1, ida.ypS), "IDAGetSensDky");
    }
    for (int s = 0; s < ida.ns; ++s) {
      const Eigen::Map<const VectorX> ys(N_VGetArrayPointer(ida.yS[s]), N), yps(N_VGetArrayPointer(ida.ypS[s]), N);
      tr.sensitivities[s].q.row(k) = ys.head(L.nq).transpose();
      tr.sensitivities[s].v.row(k) = ys.segment(L.iv(), L.nv).transpose();
      tr.sensitivities[s].vdot.row(k) = yps.segment(L.iv(), L.nv).transpose();
    }
  }
  const Eigen::Map<const VectorX> y(N_VGetArrayPointer(ida.y), N), yp(N_VGetArrayPointer(ida.yp), N);
  tr.q.row(k) = y.head(L.nq).transpose();
  tr.v.row(k) = y.segment(L.iv(), L.nv).transpose();
  tr.vdot.row(k) = yp.segment(L.iv(), L.nv).transpose();
  tr.z.row(k) = y.segment(L.iz(), L.nz).transpose();
  tr.lambda.row(k) = y.segment(L.ilambda(), L.nc).transpose();
  if (L.nc > 0) {
    const VectorX q = y.head(L.nq);
    forward_kinematics(rec.sys.model, rec.data, q);
    constraint_residual(rec.sys, rec.data, q, rec.g);
    double m, rad;
    constraint_drift(rec.sys, rec.g, m, rad);
    tr.stats.max_drift_m = std::max(tr.stats.max_drift_m, m);
    tr.stats.max_drift_rad = std::max(tr.stats.max_drift_rad, rad);
  }
}

// IDAS' counts; the residual evaluations are ours, which include the
// Jacobian's and the sensitivities'.
void integrator_statistics(void* mem, const DaeWorkspace& ws, SimulationStats& stats) {
  IDAGetNumSteps(mem, &stats.steps);
  IDAGetNumJacEvals(mem, &stats.jacobian_evals);
  IDAGetNumErrTestFails(mem, &stats.error_test_fails);
  IDAGetNumNonlinSolvConvFails(mem, &stats.nonlinear_fails);
  stats.residual_evals = ws.evals;
}

}  // namespace

Trajectory simulate(const System& sys, const VectorX& params, const InputTable& inputs,
                    const State& x0, const VectorX& t_out, const SimulationOptions& opt,
                    const SensitivityRequest* sensitivity) {
  const auto wall0 = std::chrono::steady_clock::now();
  check_request(sys, params, inputs, t_out, opt, sensitivity);
  IdaRun run(sys, params, inputs, opt.iteration_matrix);
  set_deadline(run.ws, wall0, opt.max_wall_s);
  Ida ida;
  set_up_integrator(sys, params, inputs, x0, t_out[0], opt, run, ida);
  StopSchedule stops = stop_schedule(sys, params, inputs, t_out);
  check_flag(IDASetStopTime(ida.mem, stops.times[0]), "IDASetStopTime");
  tune_corrector(ida.mem, opt, sensitivity ? sensitivity->parameters.size() : 0);
  ida.ns = sensitivity ? static_cast<int>(sensitivity->parameters.size()) : 0;
  if (ida.ns > 0) set_up_sensitivities(sys, params, inputs, x0, t_out[0], opt, *sensitivity, run, ida);

  Recorder rec(sys, run.ws.layout, t_out, ida.ns);
  record_output(rec, ida, 0);
  for (int k = 1; k < t_out.size(); ++k) {
    sunrealtype tret = t_out[k - 1];
    const int flag = solve_to(ida, stops, t_out[k], tret);
    if (flag < 0) throw_failure(flag, tret, sys, opt, run, ida);
    check_progress(ida, tret, opt);
    record_output(rec, ida, k);
  }
  integrator_statistics(ida.mem, run.ws, rec.tr.stats);
  rec.tr.stats.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return std::move(rec.tr);
}

}  // namespace alexcore
