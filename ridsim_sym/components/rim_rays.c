/* The rays of one wheel over a filleted terrain profile, in one call (components/wheels.py).

   Included after terrain_pieces.c and the definitions components/wheels.py writes in front:
     N_RAYS            number of rays; RAY_SIN, RAY_COS: sin and cos of the ray angles, which
                       increase, so the rim abscissae increase along the rays for R > 0
     SPARSITY_ROW      CasADi's column-compressed sparsity of a dense 1 x N_RAYS row
     RAYS              (optional) the exported function's name (a C identifier; RAYS_N_IN ...
                       RAYS_WORK: the names of CasADi's external-function interface beside it).
                       Without it, only ray_rows is defined, for a kernel built on the rays
                       (rim_radial.c).
   Inputs (CasADi's external-function calling convention; a NULL input is zero): the centre
   (X, Y), its velocity (Xdot, Ydot), the radius R. Outputs, rows of N_RAYS (NULL: not wanted):
   rim abscissa x, terrain height h, slope s, vertical penetration y = h - (Y - R cos psi), its
   rate s Xdot - Ydot, curvature 2C.

   Why C: looking the rays up one by one through CasADi's interpolant is a binary search and a
   generic N-d interpolation per ray (about 200 ns); the rays are sorted along x, so after one
   binary search each ray walks forward from the last one's piece (a few ns). */

/* the rows (x, h, s, y, y rate, curvature) of the rays; a NULL row is not written */
static void ray_rows(casadi_real X, casadi_real Y, casadi_real Xdot, casadi_real Ydot,
                     casadi_real R, casadi_real** row) {
  casadi_int i = piece_search(X + R * RAY_SIN[0]), k;
  for (k = 0; k < N_RAYS; ++k) {
    casadi_real x = X + R * RAY_SIN[k], u, h, s;
    if (!(x >= PIECE_START[i])) i = piece_search(x);       /* R < 0 or NaN: search afresh */
    while (i + 1 < N_PIECES && PIECE_START[i + 1] <= x) ++i;
    u = x - PIECE_START[i];
    h = PIECE_A[i] + (PIECE_B[i] + PIECE_C[i] * u) * u;
    s = PIECE_B[i] + 2 * PIECE_C[i] * u;
    if (row[0]) row[0][k] = x;
    if (row[1]) row[1][k] = h;
    if (row[2]) row[2][k] = s;
    if (row[3]) row[3][k] = h - (Y - R * RAY_COS[k]);
    if (row[4]) row[4][k] = s * Xdot - Ydot;
    if (row[5]) row[5][k] = 2 * PIECE_C[i];
  }
}

#ifdef RAYS
int RAYS(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  (void)iw; (void)w; (void)mem;
  ray_rows(arg[0] ? arg[0][0] : 0, arg[0] ? arg[0][1] : 0, arg[1] ? arg[1][0] : 0,
           arg[1] ? arg[1][1] : 0, arg[2] ? arg[2][0] : 0, res);
  return 0;
}

casadi_int RAYS_N_IN(void) { return 3; }
casadi_int RAYS_N_OUT(void) { return 6; }

const casadi_int* RAYS_SPARSITY_IN(casadi_int i) {
  return i == 2 ? SPARSITY_SCALAR : SPARSITY_PAIR;
}

const casadi_int* RAYS_SPARSITY_OUT(casadi_int i) { (void)i; return SPARSITY_ROW; }

int RAYS_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  if (sz_arg) *sz_arg = 3;
  if (sz_res) *sz_res = 6;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}
#endif
