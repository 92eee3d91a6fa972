/* FMI 2.0 Model Exchange and Co-Simulation over a ridsim model's generated functions.

   ridsim_sym/fmi/__init__.py writes config.h (the sizes, the value references, the start
   values) and compiles this file with the model's generated C code (the explicit ODE, its
   state Jacobian and the named outputs, CasADi's code), the terrain kernels that code calls and
   the terrain table (components/terrain_pieces.c), which this file fills from the FMU's
   resources/terrain.txt when the first instance is made.

   States: the coordinates q, their rates qd and the distance travelled s. The model's hull moves
   at X_cg0 + V t; here it moves at X_cg0 + s with ds/dt = the speed input, so the speed may vary
   in time: the equations are evaluated at t = 0 with X_cg0 + s in X_cg0's place and the input in
   V's (the model reads the time nowhere else; its rheonomic rates are V's). The fore-aft
   acceleration of a varying speed is not in the ride model.

   Terrain inputs (N_TERRAIN > 0, `ridsim fmu --terrain-input`): the ground is no resource but
   the elevation and slope under each contact, as planes (build_ground); each contact's
   abscissa is an output, so an importer samples its terrain there.

   Derivatives: the state Jacobian of the accelerations is the model's exact one (jac_ode);
   the derivatives with respect to s, the speed and the parameters, and every output's, are
   central differences (fmi2GetDirectionalDerivative).

   Co-Simulation: fmi2DoStep integrates with Dormand-Prince 5(4), adaptive (relative tolerance
   the parameter cs_rtol, absolute cs_rtol / 100 as in the library's runs, steps at most
   cs_max_step). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"

/* FMI 2.0's platform types and callbacks (fmi2TypesPlatform.h, fmi2FunctionTypes.h) */
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef void* fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char* fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime,
               fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void* (*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void*);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
  fmi2CallbackLogger logger;
  fmi2CallbackAllocateMemory allocateMemory;
  fmi2CallbackFreeMemory freeMemory;
  fmi2StepFinished stepFinished;
  fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
typedef struct {
  fmi2Boolean newDiscreteStatesNeeded;
  fmi2Boolean terminateSimulation;
  fmi2Boolean nominalsOfContinuousStatesChanged;
  fmi2Boolean valuesOfContinuousStatesChanged;
  fmi2Boolean nextEventTimeDefined;
  fmi2Real nextEventTime;
} fmi2EventInfo;

#define EXPORT __attribute__((visibility("default")))

/* CasADi's generated functions (the model's code) */
typedef double casadi_real;
typedef long long int casadi_int;
int ode(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int ode_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);
int jac_ode(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int jac_ode_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);
const casadi_int* jac_ode_sparsity_out(casadi_int i);
int outputs(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int outputs_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);

/* the terrain table of terrain_pieces.c (defined in the table's source, compiled beside) */
typedef struct {
  casadi_int n;
  const casadi_real *start, *a, *b, *c;
  casadi_real top;
} terrain_table;
extern terrain_table ridsim_terrain_v1;

#define N_X (2 * N_Q + 1)          /* q, qd, s */
#define I_S (2 * N_Q)
#define JAC_X_OUT 1                /* jac_ode's output jac_ode_x: d ode / d x */

typedef struct {
  fmi2CallbackFunctions cb;
  char name[128];
  fmi2Type type;
  int logging;
  double time;
  double x[N_X], dx[N_X], y[N_Y];
  double p[N_P];                   /* the model's parameters (V's and X_cg0's slots: see top) */
  double p_dae[N_P + 1];           /* what the equations are evaluated with (+ t_offset 0) */
  double terrain[2 * N_TERRAIN + 1];  /* the terrain inputs: elevations, then slopes */
  double anchor[N_TERRAIN + 1];    /* each contact's abscissa when its inputs were set */
  double pieces[4][N_TERRAIN + 2]; /* the ground they make: start, a, b, c (terrain_pieces.c) */
  int anchor_pending, table_dirty; /* inputs were set: anchor them; or rebuild the table */
  double speed, cs_rtol, cs_max_step, h_next;
  int evaluated;                   /* dx and y hold the current x, speed and p */
  int states_set;                  /* a state was set before initialization ended: keep it */
  const casadi_real** arg;
  casadi_real** res;
  casadi_int* iw;
  casadi_real* w;
  double *jac_nz;                  /* jac_ode_x's nonzeros */
  double k[7][N_X], x_new[N_X], saved_x[N_X], saved_p[N_P], saved_speed;
} Instance;

static void say(Instance* m, fmi2Status status, const char* category, const char* format, ...) {
  char text[1024];
  va_list args;
  if (!m->cb.logger) return;
  if (status == fmi2OK && !m->logging) return;
  va_start(args, format);
  vsnprintf(text, sizeof text, format, args);
  va_end(args);
  m->cb.logger(m->cb.componentEnvironment, m->name, status, category, "%s", text);
}

/* ---- the course: resources/terrain.txt, loaded once for every instance ------------------ */
static int terrain_users = 0;
static double* terrain_arrays = 0;

static void uri_to_path(const char* uri, char* path, size_t size) {
  const char* s = uri;
  size_t n = 0;
  if (strncmp(s, "file://", 7) == 0) s += 7;
  else if (strncmp(s, "file:", 5) == 0) s += 5;
  if (s[0] == '/' && s[1] != '\0' && s[2] == ':') s += 1;   /* file:///C:/... */
  while (*s && n + 1 < size) {
    if (s[0] == '%' && s[1] && s[2]) {
      char hex[3] = {s[1], s[2], 0};
      path[n++] = (char)strtol(hex, 0, 16);
      s += 3;
    } else {
      path[n++] = *s++;
    }
  }
  path[n] = '\0';
}

static int load_terrain(Instance* m, const char* resources) {
  char path[4096], file[4200];
  long long n, i;
  double top;
  FILE* handle;
  if (terrain_users++ > 0) return 0;
  if (!resources) {
    say(m, fmi2Error, "logStatusError", "no fmuResourceLocation: the course is a resource");
    terrain_users--;
    return -1;
  }
  uri_to_path(resources, path, sizeof path);
  snprintf(file, sizeof file, "%s/terrain.txt", path);
  handle = fopen(file, "r");
  if (!handle) {
    say(m, fmi2Error, "logStatusError", "cannot open the course %s", file);
    terrain_users--;
    return -1;
  }
  if (fscanf(handle, " ridsim-terrain 1 %lld %lf", &n, &top) != 2 || n <= 0) {
    say(m, fmi2Error, "logStatusError", "%s: not a ridsim terrain table", file);
    fclose(handle);
    terrain_users--;
    return -1;
  }
  terrain_arrays = (double*)calloc((size_t)(4 * n), sizeof(double));
  for (i = 0; i < n; ++i) {
    if (fscanf(handle, "%lf %lf %lf %lf", terrain_arrays + i, terrain_arrays + n + i,
               terrain_arrays + 2 * n + i, terrain_arrays + 3 * n + i) != 4) {
      say(m, fmi2Error, "logStatusError", "%s: piece %lld of %lld is damaged", file, i, n);
      fclose(handle);
      free(terrain_arrays);
      terrain_arrays = 0;
      terrain_users--;
      return -1;
    }
  }
  fclose(handle);
  ridsim_terrain_v1.start = terrain_arrays;
  ridsim_terrain_v1.a = terrain_arrays + n;
  ridsim_terrain_v1.b = terrain_arrays + 2 * n;
  ridsim_terrain_v1.c = terrain_arrays + 3 * n;
  ridsim_terrain_v1.top = top;
  ridsim_terrain_v1.n = n;
  return 0;
}

static void release_terrain(void) {
  if (--terrain_users > 0) return;
  ridsim_terrain_v1.n = 0;
  free(terrain_arrays);
  terrain_arrays = 0;
}

/* ---- the equations ---------------------------------------------------------------------- */
static void set_point(Instance* m) {
  memcpy(m->p_dae, m->p, sizeof m->p);
  m->p_dae[I_SPEED] = m->speed;
  m->p_dae[I_XCG0] = m->p[I_XCG0] + m->x[I_S];
  m->p_dae[N_P] = 0.0;                                     /* t_offset */
}

#if N_TERRAIN > 0
/* The ground of the terrain inputs (--terrain-input): about each contact, the plane of its
   elevation and slope through its abscissa when they were set (anchor), out to halfway to the
   next contact; beyond the outer contacts, half a mean spacing further, then level. The table
   the kernels read is this instance's (an FMU's instances share the kernels' one table). */
static void build_ground(Instance* m) {
  int order[N_TERRAIN], i, j, k;
  double half = 1.0, top = -HUGE_VAL;
  double* start = m->pieces[0], *a = m->pieces[1], *b = m->pieces[2], *c = m->pieces[3];
  for (i = 0; i < N_TERRAIN; ++i) order[i] = i;
  for (i = 1; i < N_TERRAIN; ++i)                    /* by abscissa, rear first */
    for (j = i; j > 0 && m->anchor[order[j - 1]] > m->anchor[order[j]]; --j) {
      k = order[j]; order[j] = order[j - 1]; order[j - 1] = k;
    }
  if (N_TERRAIN > 1)
    half = (m->anchor[order[N_TERRAIN - 1]] - m->anchor[order[0]]) / (2.0 * (N_TERRAIN - 1));
  if (!(half > 0)) half = 1.0;
  for (k = 0; k < N_TERRAIN; ++k) {
    i = order[k];
    start[k + 1] = k == 0 ? m->anchor[i] - half
                          : 0.5 * (m->anchor[order[k - 1]] + m->anchor[i]);
    b[k + 1] = m->terrain[N_TERRAIN + i];
    a[k + 1] = m->terrain[i] + b[k + 1] * (start[k + 1] - m->anchor[i]);
    c[k + 1] = 0.0;
  }
  start[0] = -1000.0;                                /* level behind and ahead */
  a[0] = a[1]; b[0] = 0.0; c[0] = 0.0;
  i = order[N_TERRAIN - 1];
  start[N_TERRAIN + 1] = m->anchor[i] + half;
  a[N_TERRAIN + 1] = m->terrain[i] + m->terrain[N_TERRAIN + i] * half;
  b[N_TERRAIN + 1] = 0.0; c[N_TERRAIN + 1] = 0.0;
  for (k = 1; k <= N_TERRAIN; ++k) {                 /* a plane is highest at an end */
    double end = a[k] + b[k] * (start[k + 1] - start[k]);
    if (a[k] > top) top = a[k];
    if (end > top) top = end;
  }
  ridsim_terrain_v1.n = 0;
  ridsim_terrain_v1.start = start; ridsim_terrain_v1.a = a;
  ridsim_terrain_v1.b = b; ridsim_terrain_v1.c = c;
  ridsim_terrain_v1.top = top;
  ridsim_terrain_v1.n = N_TERRAIN + 2;
  m->table_dirty = 0;
}
#endif

static int evaluate_at(Instance* m);

/* The contacts' abscissae now (they depend on the state only): where the inputs just set were
   sampled by the importer, which sets them at the state it has set (FMI 2.0: the inputs of the
   current time and states). 0, or -1 if the equations cannot be evaluated (then the anchors
   are taken at the next evaluation). */
static int anchor_now(Instance* m) {
#if N_TERRAIN > 0
  int k;
  m->evaluated = 0;
  build_ground(m);
  if (evaluate_at(m)) { m->anchor_pending = 1; return -1; }
  for (k = 0; k < N_TERRAIN; ++k) m->anchor[k] = m->y[ANCHOR_OUTPUT[k]];
  m->anchor_pending = 0;
  m->table_dirty = 1;
  m->evaluated = 0;
#else
  (void)m;
#endif
  return 0;
}

/* dx and y at the current point; -1 if the model's code fails or gives a non-finite value */
static int evaluate(Instance* m) {
#if N_TERRAIN > 0
  if (m->anchor_pending && anchor_now(m)) return -1;
  if (m->table_dirty || ridsim_terrain_v1.start != m->pieces[0]) {
    build_ground(m);
    m->evaluated = 0;
  }
#endif
  return evaluate_at(m);
}

static int evaluate_at(Instance* m) {
  static const double zero = 0.0;
  int i;
  if (m->evaluated) return 0;
  set_point(m);
  m->arg[0] = &zero; m->arg[1] = m->x; m->arg[2] = 0; m->arg[3] = m->p_dae; m->arg[4] = 0;
  m->res[0] = m->dx; m->res[1] = 0; m->res[2] = 0; m->res[3] = 0;
  if (ode(m->arg, m->res, m->iw, m->w, 0)) return -1;
  m->dx[I_S] = m->speed;
  m->arg[0] = &zero; m->arg[1] = m->x; m->arg[2] = m->x + N_Q; m->arg[3] = m->dx + N_Q;
  m->arg[4] = m->p_dae;
  m->res[0] = m->y;
  if (outputs(m->arg, m->res, m->iw, m->w, 0)) return -1;
  for (i = 0; i < N_X; ++i) if (!isfinite(m->dx[i])) return -1;
  m->evaluated = 1;
  return 0;
}

/* fmi2Error, said with the time and the state where the equations failed */
static fmi2Status failure(Instance* m) {
  int i;
  say(m, fmi2Error, "logStatusError",
      "the equations give no finite derivatives at t = %.6g s (distance %.6g m, speed %.6g m/s)",
      m->time, m->x[I_S], m->speed);
  for (i = 0; i < N_Q; ++i)
    say(m, fmi2Error, "logStatusError", "  %s = %.9g, rate %.9g", STATE_NAMES[i], m->x[i],
        m->x[N_Q + i]);
  m->evaluated = 0;
  return fmi2Error;
}

static fmi2Status evaluated(Instance* m) {
  return evaluate(m) == 0 ? fmi2OK : failure(m);
}

/* jac_ode_x's nonzeros at the current point into m->jac_nz (after evaluate) */
static int state_jacobian(Instance* m) {
  static const double zero = 0.0;
  int j;
  set_point(m);
  m->arg[0] = &zero; m->arg[1] = m->x; m->arg[2] = 0; m->arg[3] = m->p_dae; m->arg[4] = 0;
  m->arg[5] = m->dx; m->arg[6] = 0; m->arg[7] = 0; m->arg[8] = 0;
  for (j = 0; j < 20; ++j) m->res[j] = 0;
  m->res[JAC_X_OUT] = m->jac_nz;
  return jac_ode(m->arg, m->res, m->iw, m->w, 0);
}

/* ---- the static equilibrium and the set-up (pipeline.equilibrium, in C) ------------------- */
/* the static residual's row of coordinate i in dx and in the state Jacobian: its
   acceleration, or for a first-order state (a valve, an actuator) its rate */
static int residual_row(int i) { return FIRST_ORDER[i] ? i : N_Q + i; }

static double acceleration_norm(Instance* m) {
  double norm = 0.0;
  int i;
  for (i = 0; i < N_Q; ++i)
    if (fabs(m->dx[residual_row(i)]) > norm) norm = fabs(m->dx[residual_row(i)]);
  return norm;
}

/* solve A z = b in place (A n x n row-major, partial pivoting); -1 if singular */
static int solve_dense(double* A, double* b, int n) {
  int i, j, k, pivot;
  for (k = 0; k < n; ++k) {
    double big = 0.0, t;
    pivot = k;
    for (i = k; i < n; ++i) if (fabs(A[i * n + k]) > big) { big = fabs(A[i * n + k]); pivot = i; }
    if (big == 0.0) return -1;
    if (pivot != k) {
      for (j = 0; j < n; ++j) {
        t = A[k * n + j]; A[k * n + j] = A[pivot * n + j]; A[pivot * n + j] = t;
      }
      t = b[k]; b[k] = b[pivot]; b[pivot] = t;
    }
    for (i = k + 1; i < n; ++i) {
      double f = A[i * n + k] / A[k * n + k];
      for (j = k; j < n; ++j) A[i * n + j] -= f * A[k * n + j];
      b[i] -= f * b[k];
    }
  }
  for (k = n - 1; k >= 0; --k) {
    for (j = k + 1; j < n; ++j) b[k] -= A[k * n + j] * b[j];
    b[k] /= A[k * n + k];
  }
  return 0;
}

/* the coordinates at rest (qd = 0) where the accelerations vanish, from the current ones:
   Newton with the exact Jacobian d qdd / d q and a backtracking line search on the largest
   acceleration (solvers/equilibrium.py's method on M^-1 F); -1 if it does not converge */
static int settle(Instance* m) {
  const casadi_int* sp = jac_ode_sparsity_out(JAC_X_OUT);
  double J[N_Q * N_Q], step[N_Q], q0[N_Q], norm, alpha;
  int i, iteration;
  casadi_int col, nz;
  for (i = 0; i < N_Q; ++i) m->x[N_Q + i] = 0.0;
  m->evaluated = 0;
  if (evaluate(m)) return -1;
  for (iteration = 0; iteration < 100; ++iteration) {
    norm = acceleration_norm(m);
    if (norm < STATIC_TOL) return 0;
    if (state_jacobian(m)) return -1;
    memset(J, 0, sizeof J);
    for (col = 0; col < N_Q; ++col)
      for (nz = sp[2 + col]; nz < sp[3 + col]; ++nz) {
        casadi_int row = sp[2 + sp[1] + 1 + nz];
        for (i = 0; i < N_Q; ++i)
          if (row == residual_row(i)) J[i * N_Q + col] = m->jac_nz[nz];
      }
    for (i = 0; i < N_Q; ++i) step[i] = -m->dx[residual_row(i)];
    if (solve_dense(J, step, N_Q)) return -1;
    memcpy(q0, m->x, sizeof q0);
    for (alpha = 1.0; ; alpha *= 0.5) {
      for (i = 0; i < N_Q; ++i) m->x[i] = q0[i] + alpha * step[i];
      m->evaluated = 0;
      if (evaluate(m) == 0 && acceleration_norm(m) < (1 - 1e-4 * alpha) * norm) break;
      if (alpha < 1e-6) break;
    }
    if (!m->evaluated) return -1;
  }
  return acceleration_norm(m) < STATIC_TOL ? 0 : -1;
}

/* pipeline.equilibrium for the current parameters: the hull's terrain contacts held off, the
   targets met (a parameter moved by its output's miss until the static output is the value),
   the references set from the static position (switches on, then off), settled again */
static int set_up(Instance* m) {
  double held[N_HELD + 1];
  int k, round, met = 0;
  for (k = 0; k < N_HELD; ++k) { held[k] = m->p[HELD[k]]; m->p[HELD[k]] = 0.0; }
  for (k = 0; k < N_REFERENCES; ++k) if (REFERENCE_SWITCH[k] >= 0) m->p[REFERENCE_SWITCH[k]] = 1.0;
  for (round = 0; round < 20 && !met; ++round) {
    if (settle(m)) break;
    met = 1;
    for (k = 0; k < N_TARGETS; ++k) {
      double miss = TARGET_VALUE[k] - m->y[TARGET_OUTPUT[k]];
      m->p[TARGET_PARAMETER[k]] += miss;
      if (!(fabs(miss) < SETUP_TOL)) met = 0;
    }
    m->evaluated = 0;
  }
  if (met && evaluate(m) == 0) {
    for (k = 0; k < N_REFERENCES; ++k)
      m->p[REFERENCE_PARAMETER[k]] = m->y[REFERENCE_OUTPUT[k]] + REFERENCE_OFFSET[k]
          + (REFERENCE_OFFSET_PARAMETER[k] >= 0 ? m->p[REFERENCE_OFFSET_PARAMETER[k]] : 0.0);
    for (k = 0; k < N_REFERENCES; ++k)
      if (REFERENCE_SWITCH[k] >= 0) m->p[REFERENCE_SWITCH[k]] = 0.0;
    m->evaluated = 0;
    met = settle(m) == 0;
  } else {
    met = 0;
  }
  for (k = 0; k < N_HELD; ++k) m->p[HELD[k]] = held[k];
  m->evaluated = 0;
  return met ? 0 : -1;
}

/* ---- value references (config.h: VR_*) --------------------------------------------------- */
static double* real_slot(Instance* m, fmi2ValueReference vr, int* settable) {
  *settable = 1;
  if (vr < VR_DERIVATIVES) return &m->x[vr - VR_STATES];
  if (vr < VR_SPEED) { *settable = 0; return &m->dx[vr - VR_DERIVATIVES]; }
  if (vr == VR_SPEED) return &m->speed;
  if (vr < VR_OUTPUTS) return &m->terrain[vr - VR_TERRAIN];
  if (vr < VR_PARAMETERS) { *settable = 0; return &m->y[vr - VR_OUTPUTS]; }
  if (vr < VR_CS_RTOL) return &m->p[PARAMETER_INDEX[vr - VR_PARAMETERS]];
  if (vr == VR_CS_RTOL) return &m->cs_rtol;
  if (vr == VR_CS_MAX_STEP) return &m->cs_max_step;
  return 0;
}

/* ---- FMI 2.0: common ---------------------------------------------------------------------- */
EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String categories[]) {
  (void)n; (void)categories;
  ((Instance*)c)->logging = on;
  return fmi2OK;
}

static void reset_values(Instance* m) {
  memcpy(m->x, X_START, sizeof m->x);
  memcpy(m->p, P_START, sizeof m->p);
  m->speed = SPEED_START;
  memset(m->terrain, 0, sizeof m->terrain);
  m->anchor_pending = 1;
  m->cs_rtol = CS_RTOL_START;
  m->cs_max_step = CS_MAX_STEP_START;
  m->h_next = 0.0;
  m->time = 0.0;
  m->evaluated = 0;
  m->states_set = 0;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions* cb,
                                     fmi2Boolean visible, fmi2Boolean logging) {
  casadi_int sz_arg = 5, sz_res = 4, sz_iw = 0, sz_w = 0, a, r, i, w;
  int (*work[3])(casadi_int*, casadi_int*, casadi_int*, casadi_int*) = {ode_work, jac_ode_work,
                                                                         outputs_work};
  Instance* m;
  int k;
  (void)visible;
  if (!cb || !cb->allocateMemory || !cb->freeMemory) return 0;
  m = (Instance*)cb->allocateMemory(1, sizeof(Instance));
  if (!m) return 0;
  m->cb = *cb;
  snprintf(m->name, sizeof m->name, "%s", name ? name : "ridsim");
  m->type = type;
  m->logging = logging;
  if (!guid || strcmp(guid, GUID) != 0) {
    say(m, fmi2Error, "logStatusError", "GUID %s is not this FMU's (%s)", guid ? guid : "(none)",
        GUID);
    cb->freeMemory(m);
    return 0;
  }
  if (N_TERRAIN == 0 && load_terrain(m, resources)) { cb->freeMemory(m); return 0; }
  for (k = 0; k < 3; ++k) {
    work[k](&a, &r, &i, &w);
    if (a > sz_arg) sz_arg = a;
    if (r > sz_res) sz_res = r;
    if (i > sz_iw) sz_iw = i;
    if (w > sz_w) sz_w = w;
  }
  m->arg = (const casadi_real**)calloc((size_t)sz_arg, sizeof(casadi_real*));
  m->res = (casadi_real**)calloc((size_t)sz_res, sizeof(casadi_real*));
  m->iw = (casadi_int*)calloc((size_t)(sz_iw + 1), sizeof(casadi_int));
  m->w = (casadi_real*)calloc((size_t)(sz_w + 1), sizeof(casadi_real));
  m->jac_nz = (double*)calloc((size_t)(jac_ode_sparsity_out(JAC_X_OUT)[2 + 2 * N_Q] + 1),
                              sizeof(double));
  reset_values(m);
  return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
  Instance* m = (Instance*)c;
  if (!m) return;
  free(m->arg); free(m->res); free(m->iw); free(m->w); free(m->jac_nz);
  if (N_TERRAIN == 0) release_terrain();
  else if (ridsim_terrain_v1.start == m->pieces[0]) ridsim_terrain_v1.n = 0;
  m->cb.freeMemory(m);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined,
                                      fmi2Real tolerance, fmi2Real start, fmi2Boolean stop_defined,
                                      fmi2Real stop) {
  Instance* m = (Instance*)c;
  (void)stop_defined; (void)stop;
  if (tolerance_defined && tolerance > 0) m->cs_rtol = tolerance;
  m->time = start;
  return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
/* The start values are the exported parameters' static equilibrium; parameters set since are
   given theirs, as `--set` would (the set-up parameters found again), unless a state was set. */
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Instance* m = (Instance*)c;
  double distance = m->x[I_S];
  if (!m->states_set) {
    if (set_up(m)) {
      say(m, fmi2Error, "logStatusError", "the static equilibrium for the parameters set was "
          "not found (the vehicle cannot stand on flat ground?)");
      return failure(m);
    }
    m->x[I_S] = distance;
  }
  return evaluated(m);
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { reset_values((Instance*)c); return fmi2OK; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              fmi2Real value[]) {
  Instance* m = (Instance*)c;
  size_t j;
  int settable;
  for (j = 0; j < n; ++j) {
    double* slot = real_slot(m, vr[j], &settable);
    if (!slot) {
      say(m, fmi2Error, "logStatusError", "no Real variable has value reference %u", vr[j]);
      return fmi2Error;
    }
    if (!settable && evaluated(m) != fmi2OK) return fmi2Error;
    value[j] = *slot;
  }
  return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              const fmi2Real value[]) {
  Instance* m = (Instance*)c;
  size_t j;
  int settable;
  for (j = 0; j < n; ++j) {
    double* slot = real_slot(m, vr[j], &settable);
    if (!slot || !settable) {
      say(m, fmi2Error, "logStatusError", "value reference %u cannot be set", vr[j]);
      return fmi2Error;
    }
    if (vr[j] >= VR_PARAMETERS && vr[j] < VR_CS_RTOL
        && !(value[j] >= PARAMETER_MIN[vr[j] - VR_PARAMETERS]
             && value[j] <= PARAMETER_MAX[vr[j] - VR_PARAMETERS])) {
      say(m, fmi2Error, "logStatusError", "parameter %s = %g is outside its range [%g, %g]",
          PARAMETER_NAMES[vr[j] - VR_PARAMETERS], value[j], PARAMETER_MIN[vr[j] - VR_PARAMETERS],
          PARAMETER_MAX[vr[j] - VR_PARAMETERS]);
      return fmi2Error;
    }
    *slot = value[j];
    if (vr[j] < VR_DERIVATIVES && vr[j] != VR_STATES + I_S && value[j] != X_START[vr[j]])
      m->states_set = 1;
    if (vr[j] >= VR_TERRAIN && vr[j] < VR_OUTPUTS) m->anchor_pending = 1;
  }
  m->evaluated = 0;
  if (m->anchor_pending) anchor_now(m);
  return fmi2OK;
}

static fmi2Status none_of_type(fmi2Component c, size_t n, const char* type) {
  if (n == 0) return fmi2OK;
  say((Instance*)c, fmi2Error, "logStatusError", "this FMU has no %s variables", type);
  return fmi2Error;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Integer value[]) {
  (void)vr; (void)value; return none_of_type(c, n, "Integer");
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Boolean value[]) {
  (void)vr; (void)value; return none_of_type(c, n, "Boolean");
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                fmi2String value[]) {
  (void)vr; (void)value; return none_of_type(c, n, "String");
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Integer value[]) {
  (void)vr; (void)value; return none_of_type(c, n, "Integer");
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Boolean value[]) {
  (void)vr; (void)value; return none_of_type(c, n, "Boolean");
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                const fmi2String value[]) {
  (void)vr; (void)value; return none_of_type(c, n, "String");
}

static fmi2Status no_fmu_state(fmi2Component c) {
  say((Instance*)c, fmi2Error, "logStatusError",
      "canGetAndSetFMUstate is false: the FMU state is not kept");
  return fmi2Error;
}
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* s) {
  (void)s; return no_fmu_state(c);
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
  (void)s; return no_fmu_state(c);
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* s) {
  (void)s; return no_fmu_state(c);
}
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t* n) {
  (void)s; (void)n; return no_fmu_state(c);
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
  (void)s; (void)b; (void)n; return no_fmu_state(c);
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                          fmi2FMUstate* s) {
  (void)b; (void)n; (void)s; return no_fmu_state(c);
}

/* ---- directional derivatives -------------------------------------------------------------- */
/* known j of the directional derivative: a state (index into x), the speed, a parameter (index
   into p), or nothing the unknowns depend on (-1) */
typedef struct { double* value; int state; } Known;

static Known known_of(Instance* m, fmi2ValueReference vr) {
  Known k = {0, -1};
  if (vr < VR_DERIVATIVES) { k.value = &m->x[vr - VR_STATES]; k.state = (int)(vr - VR_STATES); }
  else if (vr == VR_SPEED) k.value = &m->speed;
  else if (vr >= VR_TERRAIN && vr < VR_OUTPUTS) {
    k.value = &m->terrain[vr - VR_TERRAIN];
    k.state = -2;                                    /* (the ground is rebuilt) */
  }
  else if (vr >= VR_PARAMETERS && vr < VR_CS_RTOL)
    k.value = &m->p[PARAMETER_INDEX[vr - VR_PARAMETERS]];
  return k;
}

/* the central difference of dx and y along the knowns' direction `seed`, for those whose
   `take` is set; into d_dx, d_y */
static int central_difference(Instance* m, Known* known, const fmi2Real seed[], const int take[],
                              size_t n_known, double* d_dx, double* d_y) {
  double scale = 0.0, size = 0.0, h, plus_dx[N_X], plus_y[N_Y];
  double kept[64];
  size_t j;
  int i, side;
  for (j = 0; j < n_known; ++j) {
    if (!take[j] || !known[j].value || seed[j] == 0.0) continue;
    if (fabs(*known[j].value) > scale) scale = fabs(*known[j].value);
    if (fabs(seed[j]) > size) size = fabs(seed[j]);
  }
  memset(d_dx, 0, sizeof(double) * N_X);
  memset(d_y, 0, sizeof(double) * N_Y);
  if (size == 0.0) return 0;
  if (n_known > 64) return -1;
  h = 1e-6 * (scale > 1.0 ? scale : 1.0) / size;
  for (j = 0; j < n_known; ++j) kept[j] = known[j].value ? *known[j].value : 0.0;
  for (side = 1; side >= -1; side -= 2) {
    for (j = 0; j < n_known; ++j)
      if (take[j] && known[j].value) *known[j].value = kept[j] + side * h * seed[j];
    m->evaluated = 0;
    m->table_dirty = 1;
    if (evaluate(m)) {
      for (j = 0; j < n_known; ++j) if (known[j].value) *known[j].value = kept[j];
      m->evaluated = 0;
      return -1;
    }
    if (side == 1) { memcpy(plus_dx, m->dx, sizeof plus_dx); memcpy(plus_y, m->y, sizeof plus_y); }
  }
  for (i = 0; i < N_X; ++i) d_dx[i] = (plus_dx[i] - m->dx[i]) / (2 * h);
  for (i = 0; i < N_Y; ++i) d_y[i] = (plus_y[i] - m->y[i]) / (2 * h);
  for (j = 0; j < n_known; ++j) if (known[j].value) *known[j].value = kept[j];
  m->evaluated = 0;
  m->table_dirty = 1;
  return 0;
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[],
                                               size_t n_unknown, const fmi2ValueReference known_vr[],
                                               size_t n_known, const fmi2Real seed[],
                                               fmi2Real out[]) {
  Instance* m = (Instance*)c;
  Known known[64];
  int exact[64], rest[64], all[64];
  double exact_dx[N_X], rest_dx[N_X], all_dx[N_X], rest_y[N_Y], all_y[N_Y];
  const casadi_int* sp = jac_ode_sparsity_out(JAC_X_OUT);   /* nrow, ncol, colind, row */
  size_t j, u;
  casadi_int col, nz;
  if (n_known > 64) {
    say(m, fmi2Error, "logStatusError", "at most 64 knowns per directional derivative");
    return fmi2Error;
  }
  for (j = 0; j < n_known; ++j) {
    known[j] = known_of(m, known_vr[j]);
    exact[j] = known[j].state >= 0 && known[j].state < I_S;
    rest[j] = !exact[j];
    all[j] = 1;
  }
  if (evaluated(m) != fmi2OK) return fmi2Error;
  /* the accelerations' exact state Jacobian along the state part of the seed */
  memset(exact_dx, 0, sizeof exact_dx);
  if (state_jacobian(m)) return failure(m);
  for (j = 0; j < n_known; ++j) {
    if (!exact[j]) continue;
    col = known[j].state;
    for (nz = sp[2 + col]; nz < sp[3 + col]; ++nz)
      exact_dx[sp[2 + sp[1] + 1 + nz]] += m->jac_nz[nz] * seed[j];
  }
  if (central_difference(m, known, seed, rest, n_known, rest_dx, rest_y)
      || central_difference(m, known, seed, all, n_known, all_dx, all_y))
    return failure(m);
  for (u = 0; u < n_unknown; ++u) {
    fmi2ValueReference vr = unknown[u];
    if (vr >= VR_DERIVATIVES && vr < VR_SPEED) {
      int i = (int)(vr - VR_DERIVATIVES);
      out[u] = exact_dx[i] + rest_dx[i];
    } else if (vr >= VR_OUTPUTS && vr < VR_PARAMETERS) {
      out[u] = all_y[vr - VR_OUTPUTS];
    } else {
      say(m, fmi2Error, "logStatusError",
          "value reference %u is not a derivative or an output", vr);
      return fmi2Error;
    }
  }
  return evaluated(m);
}

/* ---- Model Exchange ----------------------------------------------------------------------- */
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* info) {
  (void)c;
  info->newDiscreteStatesNeeded = fmi2False;
  info->terminateSimulation = fmi2False;
  info->nominalsOfContinuousStatesChanged = fmi2False;
  info->valuesOfContinuousStatesChanged = fmi2False;
  info->nextEventTimeDefined = fmi2False;
  info->nextEventTime = 0.0;
  return fmi2OK;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set_state,
                                              fmi2Boolean* enter_event_mode,
                                              fmi2Boolean* terminate) {
  (void)c; (void)no_set_state;
  *enter_event_mode = fmi2False;
  *terminate = fmi2False;
  return fmi2OK;
}
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
  ((Instance*)c)->time = time;              /* the equations do not read it (see the top) */
  return fmi2OK;
}
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
  Instance* m = (Instance*)c;
  if (n != N_X) return fmi2Error;
  memcpy(m->x, x, sizeof m->x);
  m->evaluated = 0;
  return fmi2OK;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
  Instance* m = (Instance*)c;
  if (n != N_X || evaluated(m) != fmi2OK) return fmi2Error;
  memcpy(dx, m->dx, sizeof m->dx);
  return fmi2OK;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real indicators[], size_t n) {
  (void)c; (void)indicators;
  return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
  Instance* m = (Instance*)c;
  if (n != N_X) return fmi2Error;
  memcpy(x, m->x, sizeof m->x);
  return fmi2OK;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominal[], size_t n) {
  size_t i;
  (void)c;
  for (i = 0; i < n; ++i) nominal[i] = 1.0;
  return fmi2OK;
}

/* ---- Co-Simulation: Dormand-Prince 5(4) ---------------------------------------------------- */
/* (the stages' times are not needed: the equations do not read the time, see the top) */
static const double DP_A[7][6] = {
  {0},
  {1.0 / 5},
  {3.0 / 40, 9.0 / 40},
  {44.0 / 45, -56.0 / 15, 32.0 / 9},
  {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
  {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
  {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
/* the fifth-order weights less the embedded fourth-order ones */
static const double DP_E[7] = {71.0 / 57600, 0.0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200,
                               22.0 / 525, -1.0 / 40};

/* the derivatives at state `x` into `dx` (the instance's state is restored by the caller) */
static int derivatives_at(Instance* m, const double* x, double* dx) {
  memcpy(m->x, x, sizeof m->x);
  m->evaluated = 0;
  if (evaluate(m)) return -1;
  memcpy(dx, m->dx, sizeof m->dx);
  return 0;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real step, fmi2Boolean no_prior) {
  Instance* m = (Instance*)c;
  double end = t + step, x0[N_X], h, err, scale, factor;
  long steps = 0;
  int stage, i, j;
  (void)no_prior;
  if (!(step > 0)) return step == 0 ? fmi2OK : fmi2Error;
  if (!(m->cs_rtol > 0) || !(m->cs_max_step > 0)) {
    say(m, fmi2Error, "logStatusError", "cs_rtol and cs_max_step must be > 0");
    return fmi2Error;
  }
  m->time = t;
  memcpy(x0, m->x, sizeof x0);
  if (derivatives_at(m, x0, m->k[0])) return failure(m);
  h = m->h_next > 0 ? m->h_next : 1e-4;
  while (m->time < end) {
    int last = 0;
    if (h > m->cs_max_step) h = m->cs_max_step;
    if (m->time + h >= end) { h = end - m->time; last = 1; }
    if (++steps > 10000000L || h < 1e-14 * (1.0 + fabs(m->time))) {
      memcpy(m->x, x0, sizeof x0);
      m->evaluated = 0;
      say(m, fmi2Error, "logStatusError", "the step size fell to %.3g s at t = %.6g s "
          "(distance %.6g m): the run stops there", h, m->time, x0[I_S]);
      return fmi2Error;
    }
    for (stage = 1; stage < 7; ++stage) {
      for (i = 0; i < N_X; ++i) {
        double sum = x0[i];
        for (j = 0; j < stage; ++j) sum += h * DP_A[stage][j] * m->k[j][i];
        m->x_new[i] = sum;
      }
      if (derivatives_at(m, m->x_new, m->k[stage])) {
        failure(m);
        memcpy(m->x, x0, sizeof x0);          /* the state of the last accepted step */
        return fmi2Error;
      }
    }
    err = 0.0;
    for (i = 0; i < N_X; ++i) {
      double e = 0.0;
      for (j = 0; j < 7; ++j) e += DP_E[j] * m->k[j][i];
      scale = m->cs_rtol / 100 + m->cs_rtol * fmax(fabs(x0[i]), fabs(m->x_new[i]));
      err += (h * e / scale) * (h * e / scale);
    }
    err = sqrt(err / N_X);
    factor = err > 0 ? 0.9 * pow(err, -0.2) : 5.0;
    factor = factor < 0.2 ? 0.2 : (factor > 5.0 ? 5.0 : factor);
    if (err <= 1.0) {                    /* accepted: the last stage is the next first (FSAL) */
      m->time = last ? end : m->time + h;
      memcpy(x0, m->x_new, sizeof x0);
      memcpy(m->k[0], m->k[6], sizeof m->k[0]);
      if (!last || factor < 1.0) m->h_next = h * factor;
    }
    h *= factor;
  }
  memcpy(m->x, x0, sizeof x0);
  m->evaluated = 0;
  return evaluated(m);
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t n, const fmi2Integer order[],
                                              const fmi2Real value[]) {
  (void)vr; (void)order; (void)value;
  return none_of_type(c, n, "interpolated input");
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                               size_t n, const fmi2Integer order[],
                                               fmi2Real value[]) {
  (void)vr; (void)order; (void)value;
  return none_of_type(c, n, "output derivative");
}
static fmi2Status no_status(fmi2Component c) {
  say((Instance*)c, fmi2Error, "logStatusError", "fmi2DoStep never returns fmi2Pending");
  return fmi2Discard;
}
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* v) {
  (void)s; (void)v; return no_status(c);
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* v) {
  if (s == fmi2LastSuccessfulTime) { *v = ((Instance*)c)->time; return fmi2OK; }
  return no_status(c);
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* v) {
  (void)s; (void)v; return no_status(c);
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* v) {
  if (s == fmi2Terminated) { *v = fmi2False; return fmi2OK; }
  return no_status(c);
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* v) {
  (void)s; (void)v; return no_status(c);
}
