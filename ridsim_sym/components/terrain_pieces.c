/* A filleted terrain profile as pieces, for the C kernels (components/terrain.py,
   terrain_kernel): the search every kernel shares and, with SURFACE, the surface at a point.

   Included after the definitions terrain_kernel writes in front of it:
     casadi_real, casadi_int   CasADi's number types (double, long long int by default)
     N_PIECES          number of profile pieces; PIECE_START (increasing), PIECE_A, PIECE_B,
                       PIECE_C: on piece i, h = A + B u + C u^2 with u = x - START[i]
     SURFACE           (optional) the name of the exported surface x -> (h, slope, curvature),
                       with CasADi's external-function interface beside it (SURFACE_N_IN ...
                       SURFACE_WORK). */

static const casadi_int SPARSITY_SCALAR[5] = {1, 1, 0, 1, 0};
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

#ifdef SURFACE
/* height, slope and curvature at x (NaN for NaN: the search puts NaN on piece 0) */
int SURFACE(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  casadi_real x = arg[0] ? arg[0][0] : 0, u;
  casadi_int i = piece_search(x);
  (void)iw; (void)w; (void)mem;
  u = x - PIECE_START[i];
  if (res[0]) res[0][0] = PIECE_A[i] + (PIECE_B[i] + PIECE_C[i] * u) * u;
  if (res[1]) res[1][0] = PIECE_B[i] + 2 * PIECE_C[i] * u;
  if (res[2]) res[2][0] = 2 * PIECE_C[i] + 0 * u;
  return 0;
}

casadi_int SURFACE_N_IN(void) { return 1; }
casadi_int SURFACE_N_OUT(void) { return 3; }
const casadi_int* SURFACE_SPARSITY_IN(casadi_int i) { (void)i; return SPARSITY_SCALAR; }
const casadi_int* SURFACE_SPARSITY_OUT(casadi_int i) { (void)i; return SPARSITY_SCALAR; }
int SURFACE_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  if (sz_arg) *sz_arg = 1;
  if (sz_res) *sz_res = 3;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}

#endif
