/* The terrain as run-time data for the C kernels (components/terrain.py): the process's one
   terrain table, the piece search every kernel shares and, with SURFACE, the surface at a point
   with its first and second derivatives, and the course's highest point.

   The table is not compiled into any kernel or model: a kernel reads the pieces of whatever
   profile Profile.install() put in the table, so one library serves every course. It is
   defined once per process, in a small library of its own (this file with TERRAIN_TABLE
   defined), which components/terrain.py loads with RTLD_GLOBAL before any kernel; every kernel
   and model library refers to it as an undefined symbol the loader resolves to that one.

   Included after the definitions terrain_kernel writes in front of it:
     casadi_real, casadi_int   CasADi's number types (double, long long int by default)
     SURFACE           (optional) the name of the exported surface x -> (h, slope, curvature),
                       with CasADi's external-function interface beside it (SURFACE_N_IN ...
                       SURFACE_WORK), its Jacobian JAC_SURFACE... and the Jacobian's Jacobian
                       JAC2_SURFACE... (CasADi finds them by name: jac_<name>, jac_jac_<name>),
                       and TOP, x -> the highest point of the installed course. */

/* On piece i (0 <= i < n), over [start[i], start[i + 1]), h = a + b u + c u^2 with
   u = x - start[i]; top is the highest elevation. n = 0: nothing installed. */
typedef struct {
  casadi_int n;
  const casadi_real *start, *a, *b, *c;
  casadi_real top;
} ridsim_terrain_table;

#ifdef TERRAIN_TABLE
ridsim_terrain_table ridsim_terrain_v1 = {0, 0, 0, 0, 0, 0};
#else
extern ridsim_terrain_table ridsim_terrain_v1;

#define N_PIECES (ridsim_terrain_v1.n)
#define PIECE_START (ridsim_terrain_v1.start)
#define PIECE_A (ridsim_terrain_v1.a)
#define PIECE_B (ridsim_terrain_v1.b)
#define PIECE_C (ridsim_terrain_v1.c)
/* a kernel called with no course installed fails (CasADi raises) rather than read nothing */
#define TERRAIN_MISSING (ridsim_terrain_v1.n <= 0)

static const casadi_int SPARSITY_SCALAR[5] = {1, 1, 0, 1, 0};
static const casadi_int SPARSITY_STRUCTURAL_ZERO[4] = {1, 1, 0, 0};
static const casadi_int SPARSITY_PAIR[6] = {2, 1, 0, 2, 0, 1};

/* the last piece starting at or before x (piece 0 for x before every start) */
static casadi_int piece_search(casadi_real x) {
  casadi_int lo = 0, hi = N_PIECES - 1;
  while (lo < hi) {
    casadi_int mid = (lo + hi + 1) / 2;
    if (PIECE_START[mid] <= x) lo = mid; else hi = mid - 1;
  }
  return lo;
}

/* (height, slope, curvature) at x into surface[0..2] (NaN for NaN: the search puts NaN on
   piece 0); SURFACE and the kernels that need one point (rim_radial.c) call it */
static inline void surface_at(casadi_real x, casadi_real* surface) {
  casadi_int i = piece_search(x);
  casadi_real u = x - PIECE_START[i];
  surface[0] = PIECE_A[i] + (PIECE_B[i] + PIECE_C[i] * u) * u;
  surface[1] = PIECE_B[i] + 2 * PIECE_C[i] * u;
  surface[2] = 2 * PIECE_C[i] + 0 * u;
}

#ifdef SURFACE
/* CasADi's work-size query for a function of n_in inputs and n_out outputs and no work */
static int no_work(casadi_int n_in, casadi_int n_out, casadi_int* sz_arg, casadi_int* sz_res,
                   casadi_int* sz_iw, casadi_int* sz_w) {
  if (sz_arg) *sz_arg = n_in;
  if (sz_res) *sz_res = n_out;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}

/* writes `count` of the values from `first` on into the non-NULL results res[0 ..] */
static int surface_results(const casadi_real** arg, casadi_real** res, int first, int count) {
  casadi_real surface[3];
  int k;
  if (TERRAIN_MISSING) return 1;
  surface_at(arg[0] ? arg[0][0] : 0, surface);
  for (k = 0; k < count; ++k)
    if (res[k]) res[k][0] = surface[first + k];
  return 0;
}

int SURFACE(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  (void)iw; (void)w; (void)mem;
  return surface_results(arg, res, 0, 3);
}

casadi_int SURFACE_N_IN(void) { return 1; }
casadi_int SURFACE_N_OUT(void) { return 3; }
const casadi_int* SURFACE_SPARSITY_IN(casadi_int i) { (void)i; return SPARSITY_SCALAR; }
const casadi_int* SURFACE_SPARSITY_OUT(casadi_int i) { (void)i; return SPARSITY_SCALAR; }
int SURFACE_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  return no_work(1, 3, sz_arg, sz_res, sz_iw, sz_w);
}

/* CasADi's Jacobian signature: inputs (x, h, s, kappa), outputs d(h, s, kappa)/dx = (s, kappa,
   0): the curvature is constant on a piece (its jump between pieces is not differentiated) */
int JAC_SURFACE(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w,
                int mem) {
  (void)iw; (void)w; (void)mem;
  return surface_results(arg, res, 1, 2);
}

casadi_int JAC_SURFACE_N_IN(void) { return 4; }
casadi_int JAC_SURFACE_N_OUT(void) { return 3; }
const casadi_int* JAC_SURFACE_SPARSITY_IN(casadi_int i) { (void)i; return SPARSITY_SCALAR; }
const casadi_int* JAC_SURFACE_SPARSITY_OUT(casadi_int i) {
  return i < 2 ? SPARSITY_SCALAR : SPARSITY_STRUCTURAL_ZERO;
}
int JAC_SURFACE_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  return no_work(4, 3, sz_arg, sz_res, sz_iw, sz_w);
}

/* the Jacobian's Jacobian: inputs (x, h, s, kappa, the three Jacobian outputs), outputs the 3 x
   4 blocks d(Jacobian output j)/d(Jacobian input k), j by j; only d(slope)/dx = kappa is not
   zero */
int JAC2_SURFACE(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w,
                 int mem) {
  (void)iw; (void)w; (void)mem;
  return surface_results(arg, res, 2, 1);
}

casadi_int JAC2_SURFACE_N_IN(void) { return 7; }
casadi_int JAC2_SURFACE_N_OUT(void) { return 12; }
const casadi_int* JAC2_SURFACE_SPARSITY_IN(casadi_int i) {
  return i == 6 ? SPARSITY_STRUCTURAL_ZERO : SPARSITY_SCALAR;
}
const casadi_int* JAC2_SURFACE_SPARSITY_OUT(casadi_int i) {
  return i == 0 ? SPARSITY_SCALAR : SPARSITY_STRUCTURAL_ZERO;
}
int JAC2_SURFACE_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                      casadi_int* sz_w) {
  return no_work(7, 12, sz_arg, sz_res, sz_iw, sz_w);
}

/* x -> the installed course's highest point, whatever x (the wheels' gate: a rim above it
   touches nothing; x makes it callable in a graph, and its derivatives are structurally 0) */
int TOP(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  (void)arg; (void)iw; (void)w; (void)mem;
  if (TERRAIN_MISSING) return 1;
  if (res[0]) res[0][0] = ridsim_terrain_v1.top;
  return 0;
}

casadi_int TOP_N_IN(void) { return 1; }
casadi_int TOP_N_OUT(void) { return 1; }
const casadi_int* TOP_SPARSITY_IN(casadi_int i) { (void)i; return SPARSITY_SCALAR; }
const casadi_int* TOP_SPARSITY_OUT(casadi_int i) { (void)i; return SPARSITY_SCALAR; }
int TOP_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  return no_work(1, 1, sz_arg, sz_res, sz_iw, sz_w);
}

/* its Jacobian (x, top) -> d top/dx and that one's (x, top, d top/dx) -> 2 blocks: all zero */
static int nothing(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w,
                   int mem) {
  (void)arg; (void)res; (void)iw; (void)w; (void)mem;
  return 0;
}
int JAC_TOP(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  return nothing(arg, res, iw, w, mem);
}
casadi_int JAC_TOP_N_IN(void) { return 2; }
casadi_int JAC_TOP_N_OUT(void) { return 1; }
const casadi_int* JAC_TOP_SPARSITY_IN(casadi_int i) { (void)i; return SPARSITY_SCALAR; }
const casadi_int* JAC_TOP_SPARSITY_OUT(casadi_int i) { (void)i; return SPARSITY_STRUCTURAL_ZERO; }
int JAC_TOP_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  return no_work(2, 1, sz_arg, sz_res, sz_iw, sz_w);
}
int JAC2_TOP(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  return nothing(arg, res, iw, w, mem);
}
casadi_int JAC2_TOP_N_IN(void) { return 3; }
casadi_int JAC2_TOP_N_OUT(void) { return 2; }
const casadi_int* JAC2_TOP_SPARSITY_IN(casadi_int i) {
  return i == 2 ? SPARSITY_STRUCTURAL_ZERO : SPARSITY_SCALAR;
}
const casadi_int* JAC2_TOP_SPARSITY_OUT(casadi_int i) { (void)i; return SPARSITY_STRUCTURAL_ZERO; }
int JAC2_TOP_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  return no_work(3, 2, sz_arg, sz_res, sz_iw, sz_w);
}
#endif
#endif
