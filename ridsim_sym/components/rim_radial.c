/* The continuous radial spring of one wheel (components/wheels.py, _radial_spring: eqs 2.24,
   2.28-2.30, 2.37-2.38 and, with ADAPTIVE, 4.2-4.5) in one call: the rays, the patch ends, the
   forces and, with WITH_JACOBIAN, their Jacobian by the centre's position and velocity. The
   same numbers as the CasADi formulas on CasADi's rays (the differentiable twin, which CasADi
   differentiates for sensitivities); tests compare both, values to 1e-11 and the Jacobian to
   CasADi's AD of the formulas to 1e-9.

   Included after terrain_pieces.c, rim_rays.c (without RAYS) and these definitions:
     RADIAL            the exported function's name (RADIAL_N_IN ... RADIAL_WORK beside it)
     ADAPTIVE          1: the adaptive spring (eq 4.2); 0: the idealised spring
     WITH_JACOBIAN     1: a seventh output, D = d(F_x, F_y) / d(X, Y, Xdot, Ydot)
     TERRAIN_MIDPOINT  the damping's rate (wheels.DAMPING_LAWS): 1, the terrain-imposed rate at
                       the patch's mid-point (eqs 2.28-2.29); 0, the chord patch's deflection rate
     RAY_PSI, RAY_STEP the ray angles and their spacing (rad)
   Inputs: centre (X, Y), its velocity, K, C, R. Outputs: F_x, F_y, the elastic vertical force,
   psi_rear, psi_front, in contact (1 or 0) [, D].

   Why C: the CasADi formulas find the patch ends by masked reductions over all rays (a max over
   masked positions, one-hot sums) and expand to about 7 000 straight-line operations a wheel,
   and their Jacobian to several times that; here the ends are two scans, the sums one loop, and
   the Jacobian forward differentiation by hand along the four inputs (the rays' derivatives
   follow from their slope and curvature: y_k' = s_k X' - Y', s_k' = curvature_k X'). */

/* A value and its derivatives along the centre's X and Y: the patch ends' angles and rates
   carry them (forward differentiation by hand of a few dozen operations). */
typedef struct { casadi_real v, x, y; } dual;

static dual d_of(casadi_real v, casadi_real x, casadi_real y) { dual r = {v, x, y}; return r; }
static dual d_add(dual a, dual b) { return d_of(a.v + b.v, a.x + b.x, a.y + b.y); }
static dual d_sub(dual a, dual b) { return d_of(a.v - b.v, a.x - b.x, a.y - b.y); }
static dual d_mul(dual a, dual b) {
  return d_of(a.v * b.v, a.x * b.v + a.v * b.x, a.y * b.v + a.v * b.y);
}
static dual d_div(dual a, dual b) {
  casadi_real q = a.v / b.v;
  return d_of(q, (a.x - q * b.x) / b.v, (a.y - q * b.y) / b.v);
}
static dual d_scale(casadi_real k, dual a) { return d_of(k * a.v, k * a.x, k * a.y); }
/* fmax(a, floor) and sqrt, differentiated as CasADi does (a floor that binds has slope 0) */
static dual d_floor(dual a, casadi_real floor) { return a.v > floor ? a : d_of(floor, 0, 0); }
static dual d_sqrt(dual a) {
  casadi_real r = sqrt(a.v);
  return d_of(r, a.x / (2 * r), a.y / (2 * r));
}

/* psi = atan2(px, -py) of the point p on the rim; its rate along p's rate dp */
static dual d_angle_rate(dual px, dual py, dual dpx, dual dpy) {
  return d_div(d_sub(d_mul(px, dpy), d_mul(py, dpx)), d_add(d_mul(px, px), d_mul(py, py)));
}

/* The patch end after the last inside ray `in` in the direction `dir` (+1 front, -1 rear),
   as RimSampler._crossing: where the chord from ray `in`'s terrain point to the next ray's
   leaves the circle (eqs 2.37-2.38), and the rate of that angle; `in` < 0: no inside ray (the
   formulas then take the inside point as (0, 0), as the masked sums do). Both as duals along
   (X, Y); the rate is the angle's derivative along (Xdot, Ydot), so its derivatives with
   respect to Xdot and Ydot are the angle's with respect to X and Y. */
static void patch_end(casadi_int in, casadi_int dir, const casadi_real* x, const casadi_real* h,
                      const casadi_real* s, const casadi_real* curvature, const casadi_real* y,
                      casadi_real X, casadi_real Y, casadi_real Xdot, casadi_real Ydot,
                      casadi_real R, dual* angle, dual* rate) {
  casadi_int first = dir > 0 ? 0 : N_RAYS - 1;
  casadi_int out = in < 0 ? first : in + dir;
  dual C[2] = {{X, 1, 0}, {Y, 0, 1}}, C_rate[2] = {{Xdot, 0, 0}, {Ydot, 0, 0}};
  dual P[2], P_rate[2], Q[2], Q_rate[2], A[2], d[2], dA[2], dd[2], a, b, c, D, root, den, t;
  dual px, py, da, db, dc, dD, dt, dpx, dpy;
  if (!(out >= 0 && out < N_RAYS && y[out] < 0)) {
    *angle = d_of(in < 0 ? 0 : RAY_PSI[in], 0, 0);
    *rate = d_of(0, 0, 0);
    return;
  }
  /* terrain points of the inside (P) and outside (Q) rays: x_k' = X', h_k' = s_k X',
     s_k' = curvature_k X'; they move with Xdot along the terrain */
  P[0] = P[1] = d_of(0, 0, 0);
  P_rate[0] = d_of(Xdot, 0, 0); P_rate[1] = d_of(0, 0, 0);
  if (in >= 0) {
    P[0] = d_of(x[in], 1, 0); P[1] = d_of(h[in], s[in], 0);
    P_rate[1] = d_of(Xdot * s[in], Xdot * curvature[in], 0);
  }
  Q[0] = d_of(x[out], 1, 0); Q[1] = d_of(h[out], s[out], 0);
  Q_rate[0] = d_of(Xdot, 0, 0); Q_rate[1] = d_of(Xdot * s[out], Xdot * curvature[out], 0);
  A[0] = d_sub(P[0], C[0]); A[1] = d_sub(P[1], C[1]);
  d[0] = d_sub(Q[0], P[0]); d[1] = d_sub(Q[1], P[1]);
  a = d_add(d_mul(d[0], d[0]), d_mul(d[1], d[1]));
  b = d_scale(2, d_add(d_mul(d[0], A[0]), d_mul(d[1], A[1])));
  c = d_sub(d_add(d_mul(A[0], A[0]), d_mul(A[1], A[1])), d_of(R * R, 0, 0));
  D = d_sub(d_mul(b, b), d_scale(4, d_mul(a, c)));
  /* the floors of rim_chord_crossing: out of contact the discriminant is 0 */
  root = d_sqrt(d_floor(D, 1e-30));
  den = d_scale(2, d_floor(a, 1e-300));
  t = d_div(d_sub(root, b), den);
  px = d_add(A[0], d_mul(t, d[0])); py = d_add(A[1], d_mul(t, d[1]));
  *angle = d_of(atan2(px.v, -py.v), 0, 0);
  /* its rate: the same construction differentiated along the rates of C, P and Q; the rate of
     the angle along (X', Y') = (1, 0) and (0, 1) is the angle's own derivative */
  dA[0] = d_sub(P_rate[0], C_rate[0]); dA[1] = d_sub(P_rate[1], C_rate[1]);
  dd[0] = d_sub(Q_rate[0], P_rate[0]); dd[1] = d_sub(Q_rate[1], P_rate[1]);
  da = d_scale(2, d_add(d_mul(d[0], dd[0]), d_mul(d[1], dd[1])));
  db = d_scale(2, d_add(d_add(d_mul(dd[0], A[0]), d_mul(dd[1], A[1])),
                        d_add(d_mul(d[0], dA[0]), d_mul(d[1], dA[1]))));
  dc = d_scale(2, d_add(d_mul(A[0], dA[0]), d_mul(A[1], dA[1])));
  dD = D.v > 1e-30 ? d_sub(d_scale(2, d_mul(b, db)), d_scale(4, d_add(d_mul(da, c), d_mul(a, dc))))
                   : d_of(0, 0, 0);
  dt = d_div(d_sub(d_sub(d_div(dD, d_scale(2, root)), db),
                   d_mul(t, a.v > 1e-300 ? d_scale(2, da) : d_of(0, 0, 0))), den);
  dpx = d_add(dA[0], d_add(d_mul(dt, d[0]), d_mul(t, dd[0])));
  dpy = d_add(dA[1], d_add(d_mul(dt, d[1]), d_mul(t, dd[1])));
  *rate = d_angle_rate(px, py, dpx, dpy);
  angle->x = d_angle_rate(px, py, d_of(px.x, 0, 0), d_of(py.x, 0, 0)).v;
  angle->y = d_angle_rate(px, py, d_of(px.y, 0, 0), d_of(py.y, 0, 0)).v;
}

/* Outputs F_x, F_y, elastic, psi_rear, psi_front, in contact; with WITH_JACOBIAN a seventh,
   D = d(F_x, F_y) / d(X, Y, Xdot, Ydot), 2 x 4 column-major. */
int RADIAL(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  casadi_real X = arg[0] ? arg[0][0] : 0, Y = arg[0] ? arg[0][1] : 0;
  casadi_real Xdot = arg[1] ? arg[1][0] : 0, Ydot = arg[1] ? arg[1][1] : 0;
  casadi_real K = arg[2] ? arg[2][0] : 0, C = arg[3] ? arg[3][0] : 0, R = arg[4] ? arg[4][0] : 0;
  casadi_real x[N_RAYS], h[N_RAYS], s[N_RAYS], y[N_RAYS], curvature[N_RAYS];
  casadi_real* rows[6] = {x, h, s, y, 0, curvature};
  dual front, front_rate, rear, rear_rate, half, mid, sum = {0, 0, 0};
  casadi_real half_rate, cos_a, sin_a, cos_mid, sin_mid, elastic, pushing, force;
#if TERRAIN_MIDPOINT
  dual x_mid;
  casadi_real rate_w, rate_w_d[4];
#endif
  casadi_int k, first = -1, last = -1;
  int in_contact;
  (void)iw; (void)w; (void)mem;
  ray_rows(X, Y, Xdot, Ydot, R, rows);
  for (k = 0; k < N_RAYS; ++k)
    if (y[k] >= 0) {
      if (first < 0) first = k;
      last = k;
    }
  in_contact = last >= 0;
  patch_end(last, 1, x, h, s, curvature, y, X, Y, Xdot, Ydot, R, &front, &front_rate);
  patch_end(first, -1, x, h, s, curvature, y, X, Y, Xdot, Ydot, R, &rear, &rear_rate);
  half = d_scale(0.5, d_sub(front, rear));
  mid = d_scale(0.5, d_add(front, rear));
  half_rate = 0.5 * (front_rate.v - rear_rate.v);
  cos_a = cos(half.v); sin_a = sin(half.v); cos_mid = cos(mid.v); sin_mid = sin(mid.v);
  elastic = 2 * K * R * (sin_a - half.v * cos_a);                                /* eq 2.24 */
  if (ADAPTIVE) {
    for (k = 0; k < N_RAYS; ++k) {
      casadi_real to_mid, floor_s, den, actual, ideal;
      if (!(RAY_PSI[k] >= rear.v && RAY_PSI[k] <= front.v)) continue;
      to_mid = RAY_COS[k] * cos_mid + RAY_SIN[k] * sin_mid;                 /* cos(psi - mid) */
      floor_s = 0.1 * sqrt(1 + s[k] * s[k]);
      den = fmax(RAY_COS[k] + s[k] * RAY_SIN[k], floor_s);
      actual = fmin(fmax(y[k], 0) / den, R);                                     /* eq 4.4 */
      ideal = R - R * cos_a / to_mid;                                            /* eq 4.5 */
      sum.v += (actual - ideal) * to_mid;
#if WITH_JACOBIAN
      {  /* along X and Y: y_k' = s_k X' - Y', s_k' = curvature_k X', and the patch's angles */
        casadi_real d_to_mid = RAY_SIN[k] * cos_mid - RAY_COS[k] * sin_mid;  /* per unit mid */
        casadi_real d_den = (RAY_COS[k] + s[k] * RAY_SIN[k] > floor_s
                             ? RAY_SIN[k] : 0.01 * s[k] / floor_s) * curvature[k];
        int pressed = y[k] > 0 && fmax(y[k], 0) / den < R;
        casadi_real ratio = fmax(y[k], 0) / den;
        casadi_real actual_x = pressed ? (s[k] - ratio * d_den) / den : 0;
        casadi_real actual_y = pressed ? -1 / den : 0;
        casadi_real ideal_x = R * sin_a * half.x / to_mid
                              + R * cos_a * d_to_mid * mid.x / (to_mid * to_mid);
        casadi_real ideal_y = R * sin_a * half.y / to_mid
                              + R * cos_a * d_to_mid * mid.y / (to_mid * to_mid);
        sum.x += (actual_x - ideal_x) * to_mid + (actual - ideal) * d_to_mid * mid.x;
        sum.y += (actual_y - ideal_y) * to_mid + (actual - ideal) * d_to_mid * mid.y;
      }
#endif
    }
    elastic += K * RAY_STEP * sum.v;
  }
#if TERRAIN_MIDPOINT
  /* eqs 2.28-2.29: the terrain-imposed rate at the mid-point of the chord P1P2,
     r_w = (Xdot s - Ydot) / sqrt(1 + s^2), s the terrain's slope there */
  {
    casadi_real surface[3], g, dr_ds;
    x_mid.v = X + 0.5 * R * (sin(front.v) + sin(rear.v));
    x_mid.x = 1 + 0.5 * R * (cos(front.v) * front.x + cos(rear.v) * rear.x);
    x_mid.y = 0.5 * R * (cos(front.v) * front.y + cos(rear.v) * rear.y);
    surface_at(x_mid.v, surface);
    g = 1 / sqrt(1 + surface[1] * surface[1]);
    rate_w = (Xdot * surface[1] - Ydot) * g;
    dr_ds = (Xdot + Ydot * surface[1]) * g * g * g;       /* d r_w / d s */
    rate_w_d[0] = dr_ds * surface[2] * x_mid.x;
    rate_w_d[1] = dr_ds * surface[2] * x_mid.y;
    rate_w_d[2] = surface[1] * g;
    rate_w_d[3] = -g;
  }
  pushing = elastic + C * rate_w;
#else
  pushing = elastic + C * R * sin_a * half_rate;   /* d/dt R (1 - cos a): the chord patch's */
#endif
  force = in_contact ? fmax(pushing, 0) : 0;
  if (res[0]) res[0][0] = -force * sin_mid;
  if (res[1]) res[1][0] = force * cos_mid;
  if (res[2]) res[2][0] = (in_contact ? fmax(elastic, 0) : 0) * cos_mid;
  if (res[3]) res[3][0] = rear.v;
  if (res[4]) res[4][0] = front.v;
  if (res[5]) res[5][0] = in_contact;
#if WITH_JACOBIAN
  if (res[6]) {
    /* force' along X, Y, Xdot, Ydot; angles depend on X and Y only, the half-angle rate on all
       four (its Xdot and Ydot derivatives are the half-angle's X and Y ones) */
    casadi_real angle_d[4] = {half.x, half.y, 0, 0}, mid_d[4] = {mid.x, mid.y, 0, 0};
    casadi_real elastic_d[2], rate_d[4];
    casadi_real slope = in_contact && pushing > 0;
    elastic_d[0] = 2 * K * R * half.v * sin_a * half.x + K * RAY_STEP * sum.x * ADAPTIVE;
    elastic_d[1] = 2 * K * R * half.v * sin_a * half.y + K * RAY_STEP * sum.y * ADAPTIVE;
    rate_d[0] = 0.5 * (front_rate.x - rear_rate.x);
    rate_d[1] = 0.5 * (front_rate.y - rear_rate.y);
    rate_d[2] = half.x;
    rate_d[3] = half.y;
    for (k = 0; k < 4; ++k) {
#if TERRAIN_MIDPOINT
      casadi_real force_d = slope * ((k < 2 ? elastic_d[k] : 0) + C * rate_w_d[k]);
#else
      casadi_real force_d = slope * ((k < 2 ? elastic_d[k] : 0)
                                     + C * R * (cos_a * angle_d[k] * half_rate
                                                + sin_a * rate_d[k]));
#endif
      res[6][2 * k] = -force_d * sin_mid - force * cos_mid * mid_d[k];
      res[6][2 * k + 1] = force_d * cos_mid - force * sin_mid * mid_d[k];
    }
  }
#endif
  return 0;
}

casadi_int RADIAL_N_IN(void) { return 5; }
casadi_int RADIAL_N_OUT(void) { return 6 + WITH_JACOBIAN; }

const casadi_int* RADIAL_SPARSITY_IN(casadi_int i) {
  return i < 2 ? SPARSITY_PAIR : SPARSITY_SCALAR;
}

static const casadi_int SPARSITY_D[14] = {2, 4, 0, 2, 4, 6, 8, 0, 1, 0, 1, 0, 1, 0, 1};

const casadi_int* RADIAL_SPARSITY_OUT(casadi_int i) { return i == 6 ? SPARSITY_D : SPARSITY_SCALAR; }

int RADIAL_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  if (sz_arg) *sz_arg = 5;
  if (sz_res) *sz_res = 6 + WITH_JACOBIAN;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}
