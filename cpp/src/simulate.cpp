#include <algorithm>
#include <cmath>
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
// is iterated as IDAS would (its rate test, to the Newton tolerance). On a
// 13-parameter card-A Jacobian: 11 % less time, the error against central
// differences unchanged (median 2.4 %, worst 13.9 %; docs/estimation.md).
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
  IdaRun(const System& s, const VectorX& p, const InputTable& in) : ws(s, p, in) {}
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
                                             N_VGetArrayPointer(r),
                                             run->sensitivity_parameters, run->sensitivity_steps, s.data(), sp.data(),
                                             out.data());
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    run->callback_error = e.what();
    return -1;
  }
}

int jacobian_fn(sunrealtype t, sunrealtype cj, N_Vector y, N_Vector yp, N_Vector r, SUNMatrix J, void* user,
                N_Vector, N_Vector, N_Vector) {
  auto* run = static_cast<IdaRun*>(user);
  sunrealtype h = 0.0;
  IDAGetCurrentStep(run->mem, &h);
  IDAGetErrWeights(run->mem, run->ewt);
  try {
    return dae_jacobian(run->ws, t, cj, h, N_VGetArrayPointer(y), N_VGetArrayPointer(yp), N_VGetArrayPointer(r),
                        N_VGetArrayPointer(run->ewt), SUNDenseMatrix_Data(J)) ? 0 : 1;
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

std::string describe_failure(const System& sys, DaeWorkspace& ws, const VectorX& q) {
  // Which constraint or body: a rank-deficient constraint Jacobian names the
  // constraints; otherwise the body with the largest residual.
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

// The sensitivity residual's difference step, relative to the parameter's
// scale: at 1e-7 the quotients drowned in round-off (the corrector failed at
// the first input change); 1e-4 leaves a truncation error of ~1e-4 relative.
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
    const double h = 1e-6 * parameter_scale(params[i]);
    auto at = [&](double s, VectorX& y, VectorX& yp) {
      VectorX p = params;
      p[i] += s;
      State x = x0;
      if (!req.initial.empty()) {
        const State& d = req.initial[k];
        if (d.q.size()) x.q += s * d.q;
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

}  // namespace

Trajectory simulate(const System& sys, const VectorX& params, const InputTable& inputs,
                    const State& x0, const VectorX& t_out, const SimulationOptions& opt,
                    const SensitivityRequest* sensitivity) {
  const auto wall0 = std::chrono::steady_clock::now();
  inputs.check();
  check_parameter_values(sys, params);
  if (t_out.size() < 1) throw ModelError("simulate: no output times");
  for (int k = 1; k < t_out.size(); ++k)
    if (!(t_out[k] > t_out[k - 1])) throw ModelError("simulate: output times must be strictly increasing");
  if (!(opt.rtol > 0) || !(opt.atol_q > 0) || !(opt.atol_v > 0)) throw ModelError("simulate: tolerances must be positive");

  IdaRun run(sys, params, inputs);
  DaeWorkspace& ws = run.ws;
  const DaeLayout& L = ws.layout;
  if (opt.max_wall_s > 0) {
    ws.has_deadline = true;
    ws.deadline = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(opt.max_wall_s));
  }
  const int N = L.size();
  Ida ida;
  check_flag(SUNContext_Create(nullptr, &ida.ctx), "SUNContext_Create");
  ida.y = N_VNew_Serial(N, ida.ctx);
  ida.yp = N_VNew_Serial(N, ida.ctx);
  ida.atol = N_VNew_Serial(N, ida.ctx);
  ida.id = N_VNew_Serial(N, ida.ctx);
  ida.ewt = N_VNew_Serial(N, ida.ctx);
  Eigen::Map<VectorX> y(N_VGetArrayPointer(ida.y), N), yp(N_VGetArrayPointer(ida.yp), N);
  Eigen::Map<VectorX> atol(N_VGetArrayPointer(ida.atol), N), id(N_VGetArrayPointer(ida.id), N);
  initial_vectors(sys, L, params, inputs, t_out[0], x0, y, yp);
  atol.head(L.nq).setConstant(opt.atol_q);
  atol.segment(L.iv(), L.nv).setConstant(opt.atol_v);
  atol.segment(L.iz(), L.nz).setConstant(opt.atol_q);
  // Algebraic variables are excluded from the error test; their weights only
  // set how far Newton converges. Measured on a 120 s ALEX flight: tighter
  // weights on mu (down to 1e-6) leave the drift at ~5e-8 m (it follows the
  // joint-angle tolerance times the 5 m lever arm) and cost up to 2x time.
  atol.segment(L.ilambda(), L.nc).setConstant(1e-3);
  atol.tail(N - L.imu()).setConstant(1.0);
  id.head(L.ilambda()).setConstant(1.0);
  id.tail(N - L.ilambda()).setZero();

  ida.mem = IDACreate(ida.ctx);
  if (!ida.mem) throw SimulationError("IDACreate failed");
  check_flag(IDAInit(ida.mem, residual_fn, t_out[0], ida.y, ida.yp), "IDAInit");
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
  // From a steady state the integrator would grow its step past an input
  // change it has not seen yet; it stops on every kink of the inputs instead
  // (of the delayed commands too) and is free to take long steps between.
  std::vector<double> stops = inputs.kinks();
  const double t_end = t_out[t_out.size() - 1];
  const double delay = sys.actuator ? sys.actuator->delay(params) : 0.0;
  if (delay > 0) {
    const size_t n = stops.size();
    for (size_t i = 0; i < n; ++i) stops.push_back(stops[i] + delay);
    std::sort(stops.begin(), stops.end());
  }
  stops.erase(std::remove_if(stops.begin(), stops.end(), [&](double s) { return s <= t_out[0] || s >= t_end; }),
              stops.end());
  stops.push_back(t_end);
  size_t next_stop = 0;
  check_flag(IDASetStopTime(ida.mem, stops[0]), "IDASetStopTime");
  // Measured on ALEX: more Newton iterations and fewer Jacobian updates per
  // change of the step size cut the residual evaluations by a third. Not so
  // with many sensitivities, where every corrector iteration costs a residual
  // per sensitivity more: their runs refresh the iteration matrix on a 1 %
  // change of cj. Card A, one sensitivity run: 13 parameters 1.20 -> 1.05 s
  // (twice the Jacobians, 40 % fewer corrector iterations, sensitivity
  // corrector failures 631 -> 47), 6 parameters 0.68 -> 0.65 s, 3 parameters
  // 0.46 -> 0.51 s: hence from 6 on.
  check_flag(IDASetMaxNonlinIters(ida.mem, 8), "IDASetMaxNonlinIters");
  const size_t n_sensitivities = sensitivity ? sensitivity->parameters.size() : 0;
  check_flag(IDASetDeltaCjLSetup(ida.mem, n_sensitivities >= 6 ? 0.01 : 0.5), "IDASetDeltaCjLSetup");
  // Newton converged 30x tighter than IDA's default (0.33): the error test no
  // longer sees Newton's leftovers, so it fails less and steps are longer.
  // Measured on the 120 s ALEX mechanism at rtol 1e-6: steps 6421 -> 3176,
  // residuals 16375 -> 9787, drift 1.4e-8 -> 1.5e-9 m. Newton's target is
  // rtol x coefficient, which must stay above the round-off floor of the
  // ill-conditioned iteration matrix (~1e-9: at rtol 1e-9 and 0.01 IDA fails
  // at t0, at 1e-8 single outputs glitch), so the coefficient grows back to
  // 0.33 for tight tolerances.
  const double newton = opt.newton_coefficient > 0 ? opt.newton_coefficient
                                                   : std::clamp(1e-9 / opt.rtol, 0.01, 0.33);
  check_flag(IDASetNonlinConvCoef(ida.mem, newton), "IDASetNonlinConvCoef");

  std::vector<double> pbar;
  if (sensitivity) {
    const SensitivityRequest& req = *sensitivity;
    for (int i : req.parameters)
      if (i < 0 || i >= params.size()) throw ModelError("simulate: sensitivity parameter index out of range");
    if (!req.initial.empty() && req.initial.size() != req.parameters.size())
      throw ModelError("simulate: one initial sensitivity per parameter expected");
    ida.ns = static_cast<int>(req.parameters.size());
  }
  if (ida.ns > 0) {
    const SensitivityRequest& req = *sensitivity;
    ida.yS = N_VCloneVectorArray(ida.ns, ida.y);
    ida.ypS = N_VCloneVectorArray(ida.ns, ida.y);
    initial_sensitivities(sys, L, params, inputs, t_out[0], x0, req, ida);
    run.sensitivity_parameters = req.parameters;
    for (int i : req.parameters) {
      pbar.push_back(parameter_scale(params[i]));
      run.sensitivity_steps.push_back(kSensitivityStep * pbar.back());
    }
    check_flag(IDASensInit(ida.mem, ida.ns, IDA_STAGGERED, sensitivity_residual_fn, ida.yS, ida.ypS), "IDASensInit");
    check_flag(IDASetSensParams(ida.mem, nullptr, pbar.data(), run.sensitivity_parameters.data()), "IDASetSensParams");
    // The sensitivities' absolute tolerances (which only steer their
    // corrector: they are out of the error test) are the states' scaled by
    // the parameter, and 100 times looser: with the states' own (IDAS' "EE"
    // tolerances) the corrector's target lay below the round-off of the
    // difference quotients and IDAS failed at hmin (ALEX, card A, t = 7.5 s).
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
    // and IDAS retries with a fresh iteration matrix. A 13-parameter card-A
    // Jacobian: 1.2 s with 3, 1.3-1.4 s with 4, 1.7-2.2 s with 8, the same
    // sensitivities to 0.01 % of their error.
    check_flag(IDASetSensMaxNonlinIters(ida.mem, 3), "IDASetSensMaxNonlinIters");
  }

  Trajectory tr;
  const int n_out = static_cast<int>(t_out.size());
  tr.t = t_out;
  tr.q.resize(n_out, L.nq);
  tr.v.resize(n_out, L.nv);
  tr.vdot.resize(n_out, L.nv);
  tr.z.resize(n_out, L.nz);
  tr.lambda.resize(n_out, L.nc);
  Data data(sys.model);
  VectorX g;
  tr.sensitivities.resize(ida.ns);
  for (TrajectorySensitivity& d : tr.sensitivities) {
    d.q.resize(n_out, L.nq);
    d.v.resize(n_out, L.nv);
    d.vdot.resize(n_out, L.nv);
  }
  auto record_sensitivities = [&](int k) {
    if (k > 0) {
      sunrealtype tret = 0.0;
      check_flag(IDAGetSens(ida.mem, &tret, ida.yS), "IDAGetSens");
      check_flag(IDAGetSensDky(ida.mem, t_out[k], 1, ida.ypS), "IDAGetSensDky");
    }
    for (int s = 0; s < ida.ns; ++s) {
      const Eigen::Map<const VectorX> ys(N_VGetArrayPointer(ida.yS[s]), N), yps(N_VGetArrayPointer(ida.ypS[s]), N);
      tr.sensitivities[s].q.row(k) = ys.head(L.nq).transpose();
      tr.sensitivities[s].v.row(k) = ys.segment(L.iv(), L.nv).transpose();
      tr.sensitivities[s].vdot.row(k) = yps.segment(L.iv(), L.nv).transpose();
    }
  };
  auto record = [&](int k) {
    if (ida.ns > 0) record_sensitivities(k);
    tr.q.row(k) = y.head(L.nq).transpose();
    tr.v.row(k) = y.segment(L.iv(), L.nv).transpose();
    tr.vdot.row(k) = yp.segment(L.iv(), L.nv).transpose();
    tr.z.row(k) = y.segment(L.iz(), L.nz).transpose();
    tr.lambda.row(k) = y.segment(L.ilambda(), L.nc).transpose();
    if (L.nc > 0) {
      const VectorX q = y.head(L.nq);
      forward_kinematics(sys.model, data, q);
      constraint_residual(sys, data, q, g);
      double m, rad;
      constraint_drift(sys, g, m, rad);
      tr.stats.max_drift_m = std::max(tr.stats.max_drift_m, m);
      tr.stats.max_drift_rad = std::max(tr.stats.max_drift_rad, rad);
    }
  };
  record(0);
  for (int k = 1; k < n_out; ++k) {
    sunrealtype tret = t_out[k - 1];
    int flag = IDA_SUCCESS;
    for (;;) {
      flag = IDASolve(ida.mem, t_out[k], &tret, ida.y, ida.yp, IDA_NORMAL);
      if (flag != IDA_TSTOP_RETURN) break;
      while (next_stop + 1 < stops.size() && stops[next_stop] <= tret) ++next_stop;
      check_flag(IDASetStopTime(ida.mem, stops[next_stop]), "IDASetStopTime");
      if (tret >= t_out[k]) break;
    }
    if (flag < 0) {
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
      else
        msg << "integration failed at t = " << tcur << " s (" << IDAGetReturnFlagName(flag) << "): " << run.last_error
            << describe_failure(sys, ws, y.head(L.nq));
      throw SimulationError(msg.str());
    }
    long steps_so_far = 0;
    IDAGetNumSteps(ida.mem, &steps_so_far);
    if (steps_so_far > opt.max_steps) {
      std::ostringstream msg;
      msg << "simulation stopped at t = " << tret << " s: step budget of " << opt.max_steps << " steps exhausted";
      throw SimulationError(msg.str());
    }
    if (!y.allFinite()) {
      std::ostringstream msg;
      msg << "integration diverged at t = " << tret << " s (state not finite)";
      throw SimulationError(msg.str());
    }
    record(k);
  }
  long nst = 0, nre = 0, nje = 0, netf = 0, nncf = 0;
  IDAGetNumSteps(ida.mem, &nst);
  IDAGetNumResEvals(ida.mem, &nre);
  IDAGetNumJacEvals(ida.mem, &nje);
  IDAGetNumErrTestFails(ida.mem, &netf);
  IDAGetNumNonlinSolvConvFails(ida.mem, &nncf);
  tr.stats.steps = nst;
  tr.stats.residual_evals = ws.evals;
  tr.stats.jacobian_evals = nje;
  tr.stats.error_test_fails = netf;
  tr.stats.nonlinear_fails = nncf;
  tr.stats.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return tr;
}

}  // namespace alexcore
