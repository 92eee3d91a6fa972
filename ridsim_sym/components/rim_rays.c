/* The rays of one wheel over a filleted terrain profile, in one call (components/wheels.py).

   Included after the per-terrain definitions that components/wheels.py writes in front of it:
     casadi_real, casadi_int   CasADi's number types (double, long long int by default)
     RAYS              the function's name (a C identifier; RAYS_N_IN ... RAYS_WORK: the
                       names of CasADi's external-function interface beside it)
     N_RAYS            number of rays; RAY_SIN, RAY_COS: sin and cos of the ray angles, which
                       increase, so the rim abscissae increase along the rays for R > 0
     N_PIECES          number of profile pieces; PIECE_START (increasing), PIECE_A, PIECE_B,
                       PIECE_C: on piece i, h = A + B u + C u^2 with u = x - START[i]
     SPARSITY_ROW      CasADi's column-compressed sparsity of a dense 1 x N_RAYS row
   Inputs (CasADi's external-function calling convention; a NULL input is zero): the centre
   (X, Y), its velocity (Xdot, Ydot), the radius R. Outputs, rows of N_RAYS (NULL: not wanted):
   rim abscissa x, terrain height h, slope s, vertical penetration y = h - (Y - R cos psi), its
   rate s Xdot - Ydot, curvature 2C.

   Why C: looking the rays up one by one through CasADi's interpolant is a binary search and a
   generic N-d interpolation per ray (about 200 ns); the rays are sorted along x, so after one
   binary search each ray walks forward from the last one's piece (a few ns). */

static const casadi_int RAYS_SPARSITY_SCALAR[5] = {1, 1, 0, 1, 0};
static const casadi_int RAYS_SPARSITY_PAIR[6] = {2, 1, 0, 2, 0, 1};

/* the last piece starting at or before x (piece 0 for x before every start) */
static casadi_int RAYS_SEARCH(casadi_real x) {
  casadi_int lo = 0, hi = N_PIECES - 1;
  while (lo < hi) {
    casadi_int mid = (lo + hi + 1) / 2;
    if (PIECE_START[mid] <= x) lo = mid; else hi = mid - 1;
  }
  return lo;
}

int RAYS(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  casadi_real X = arg[0] ? arg[0][0] : 0, Y = arg[0] ? arg[0][1] : 0;
  casadi_real Xdot = arg[1] ? arg[1][0] : 0, Ydot = arg[1] ? arg[1][1] : 0;
  casadi_real R = arg[2] ? arg[2][0] : 0;
  casadi_int i = RAYS_SEARCH(X + R * RAY_SIN[0]), k;
  (void)iw; (void)w; (void)mem;
  for (k = 0; k < N_RAYS; ++k) {
    casadi_real x = X + R * RAY_SIN[k], u, h, s;
    if (!(x >= PIECE_START[i])) i = RAYS_SEARCH(x);       /* R < 0 or NaN: search afresh */
    while (i + 1 < N_PIECES && PIECE_START[i + 1] <= x) ++i;
    u = x - PIECE_START[i];
    h = PIECE_A[i] + (PIECE_B[i] + PIECE_C[i] * u) * u;
    s = PIECE_B[i] + 2 * PIECE_C[i] * u;
    if (res[0]) res[0][k] = x;
    if (res[1]) res[1][k] = h;
    if (res[2]) res[2][k] = s;
    if (res[3]) res[3][k] = h - (Y - R * RAY_COS[k]);
    if (res[4]) res[4][k] = s * Xdot - Ydot;
    if (res[5]) res[5][k] = 2 * PIECE_C[i];
  }
  return 0;
}

casadi_int RAYS_N_IN(void) { return 3; }
casadi_int RAYS_N_OUT(void) { return 6; }

const casadi_int* RAYS_SPARSITY_IN(casadi_int i) {
  return i == 2 ? RAYS_SPARSITY_SCALAR : RAYS_SPARSITY_PAIR;
}

const casadi_int* RAYS_SPARSITY_OUT(casadi_int i) { (void)i; return SPARSITY_ROW; }

int RAYS_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  if (sz_arg) *sz_arg = 3;
  if (sz_res) *sz_res = 6;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}
