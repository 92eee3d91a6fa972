/* The belt loop of one track (components/track.py, _loop: eqs 2.42-2.57 and the improved
   bridging of sec 4.2.2.3) in one call: the loop length, the upper strand, the pull of unit
   tension on every wheel and each feeler's deflection, with WITH_JACOBIAN their Jacobian by
   the wheel centres. The same arithmetic, operation for operation, as the CasADi formulas
   (_loop), which stay as its differentiable twin; tests compare both, values and Jacobian,
   to 1e-11.

   Included after terrain_pieces.c and these definitions (components/track.py writes them):
     LOOP              the exported function's name (LOOP_N_IN ... LOOP_WORK beside it)
     N_WHEELS          wheels in loop order: idler, road wheels N..1, sprocket
     SAMPLES           chord points per span below the wheels (eq 2.50)
     BRIDGING          1: the spans below pull their wheels by sec 4.2.2.3 (_bridged)
     BRIDGING_DEFLECTION  the terrain deflection over which that hands over (m)
     WITH_JACOBIAN     1: a twelfth output, D = d(outputs stacked) / d(centres), in the
                       sparsity of the formulas' Jacobian (SPARSITY_D)
     SPARSITY_PULL, SPARSITY_RADII  the dense 2 x N_WHEELS and N_WHEELS x 1 sparsities
   Inputs: centres (2 x N_WHEELS, column-major), radii (N_WHEELS). Outputs as _loop's: L, d,
   pull, then per feeler (front, rear) deflection, P, Q, peak.

   Why C: the formulas find each span's point of largest deflection by masked reductions (a
   max over masked positions, one-hot sums) over its 16 samples and look the terrain up at
   114 points a call; CasADi's Jacobian of that is the chain through every sample. Here the
   point is one scan, and the Jacobian forward differentiation along the 2 N_WHEELS centre
   coordinates, with the derivative rules of CasADi's calculus (a tie of fmax or fmin splits
   the derivative half and half; a condition has none), so that both agree to rounding. */

#define N_DIR (2 * N_WHEELS)
#define N_USED (WITH_JACOBIAN ? N_DIR : 0)        /* derivatives carried: none for values */
#define OUT_ROWS (2 + 2 * N_WHEELS + 14)           /* the outputs' entries, stacked */
#define TWO_PI 6.283185307179586                   /* 2 * numpy.pi, as the formulas add it */

typedef struct { casadi_real v, d[WITH_JACOBIAN ? N_DIR : 1]; } dual;

static dual constant(casadi_real v) {
  dual r;
  casadi_int k;
  r.v = v;
  for (k = 0; k < N_USED; ++k) r.d[k] = 0;
  return r;
}

/* r = a f_a + b f_b with value v: every binary rule below is this chain rule */
static dual chain2(casadi_real v, dual a, casadi_real f_a, dual b, casadi_real f_b) {
  dual r;
  casadi_int k;
  r.v = v;
  for (k = 0; k < N_USED; ++k) r.d[k] = f_a * a.d[k] + f_b * b.d[k];
  return r;
}

static dual chain1(casadi_real v, dual a, casadi_real f_a) {
  dual r;
  casadi_int k;
  r.v = v;
  for (k = 0; k < N_USED; ++k) r.d[k] = f_a * a.d[k];
  return r;
}

static dual add(dual a, dual b) { return chain2(a.v + b.v, a, 1, b, 1); }
static dual sub(dual a, dual b) { return chain2(a.v - b.v, a, 1, b, -1); }
static dual mul(dual a, dual b) { return chain2(a.v * b.v, a, b.v, b, a.v); }
static dual dvd(dual a, dual b) {
  casadi_real f = a.v / b.v;
  return chain2(f, a, 1 / b.v, b, -f / b.v);
}
static dual scale(casadi_real k, dual a) { return chain1(k * a.v, a, k); }
static dual plus(casadi_real k, dual a) { return chain1(k + a.v, a, 1); }
static dual sq(dual a) { return chain1(a.v * a.v, a, 2 * a.v); }
static dual dsqrt(dual a) {
  casadi_real f = sqrt(a.v);
  return chain1(f, a, 1 / (2 * f));
}
static dual dcos(dual a) { return chain1(cos(a.v), a, -sin(a.v)); }
static dual dsin(dual a) { return chain1(sin(a.v), a, cos(a.v)); }
static dual dacos(dual a) { return chain1(acos(a.v), a, -1 / sqrt(1 - a.v * a.v)); }
static dual dfabs(dual a) {
  return chain1(fabs(a.v), a, a.v > 0 ? 1 : (a.v < 0 ? -1 : 0));
}
static dual datan2(dual y, dual x) {
  casadi_real t = y.v * y.v + x.v * x.v;
  return chain2(atan2(y.v, x.v), y, x.v / t, x, -y.v / t);
}
static dual dfmax(dual a, dual b) {
  casadi_real f_a = b.v <= a.v, f_b = a.v <= b.v, c = f_a + f_b;
  return chain2(fmax(a.v, b.v), a, f_a / c, b, f_b / c);
}
static dual dfmin(dual a, dual b) {
  casadi_real f_a = a.v <= b.v, f_b = b.v <= a.v, c = f_a + f_b;
  return chain2(fmin(a.v, b.v), a, f_a / c, b, f_b / c);
}

typedef struct { dual x, y; } point;

static point pt(dual x, dual y) { point p = {x, y}; return p; }
static point pt_sub(point a, point b) { return pt(sub(a.x, b.x), sub(a.y, b.y)); }
static point pt_add(point a, point b) { return pt(add(a.x, b.x), add(a.y, b.y)); }
static point pt_scale(dual k, point a) { return pt(mul(k, a.x), mul(k, a.y)); }
static point pt_div(point a, dual k) { return pt(dvd(a.x, k), dvd(a.y, k)); }
static dual norm(point a) { return dsqrt(add(sq(a.x), sq(a.y))); }

/* the terrain's height at x, which moves with x along its slope; `piece` is a hint (the
   last piece found), kept for the next look-up */
static dual height(dual x, casadi_int* piece) {
  casadi_int i = *piece;
  casadi_real u;
  if (!(x.v >= PIECE_START[i]) || (i + 1 < N_PIECES && PIECE_START[i + 1] <= x.v))
    i = piece_search(x.v);
  *piece = i;
  u = x.v - PIECE_START[i];
  return chain1(PIECE_A[i] + (PIECE_B[i] + PIECE_C[i] * u) * u, x, PIECE_B[i] + 2 * PIECE_C[i] * u);
}

/* belt_tangent: the tangency points on circles 1 and 2 of the span from 1 to 2, and its
   outward normal */
static void tangent(point c1, dual r1, point c2, dual r2, point* T1, point* T2, point* n) {
  point d = pt_sub(c2, c1), unit;
  dual length = norm(d), theta = dacos(dvd(sub(r1, r2), length));
  dual c = dcos(theta), s = dsin(theta);
  unit = pt_div(d, length);
  *n = pt(add(mul(c, unit.x), mul(s, unit.y)), add(mul(scale(-1, s), unit.x), mul(c, unit.y)));
  if (T1) *T1 = pt_add(c1, pt_scale(r1, *n));
  if (T2) *T2 = pt_add(c2, pt_scale(r2, *n));
}

/* _turn: the angle the belt turns through from the arriving to the leaving normal */
static dual turn(point arriving, point leaving, int is_signed) {
  dual t = datan2(sub(mul(arriving.x, leaving.y), mul(arriving.y, leaving.x)),
                  add(mul(arriving.x, leaving.x), mul(arriving.y, leaving.y)));
  return is_signed || t.v >= 0 ? t : plus(TWO_PI, t);
}

static point lifted(point p, casadi_int* piece) { return pt(p.x, dfmax(p.y, height(p.x, piece))); }

typedef struct { dual length, deflection; point peak, leaving_P, leaving_Q, middle; } span_out;

/* deflected_span: the span from P to Q pushed up by the terrain (eqs 2.50-2.56) */
static span_out deflected(point P, point Q, casadi_int* piece) {
  span_out o;
  dual x[SAMPLES], chord[SAMPLES], ground[SAMPLES], normal[SAMPLES], track[SAMPLES];
  dual cos_phi, largest, u_peak, y_peak, xs_prev, ys_prev, piece_len;
  dual x_mid, line_mid, dx_span = sub(Q.x, P.x), dy_span = sub(Q.y, P.y);
  casadi_real u[SAMPLES];
  casadi_int k, last = -1;
  for (k = 0; k < SAMPLES; ++k) {
    u[k] = (casadi_real)(k + 1) / (SAMPLES + 1);
    x[k] = add(P.x, scale(u[k], dx_span));
    chord[k] = add(P.y, scale(u[k], dy_span));
    ground[k] = height(x[k], piece);
  }
  cos_phi = dvd(dfabs(dx_span), dfmax(norm(pt(dx_span, dy_span)), constant(1e-12)));
  for (k = 0; k < SAMPLES; ++k) normal[k] = mul(sub(ground[k], chord[k]), cos_phi); /* 2.53 */
  largest = normal[0];
  for (k = 1; k < SAMPLES; ++k) largest = dfmax(largest, normal[k]);
  o.deflection = dfmax(largest, constant(0));
  for (k = 0; k < SAMPLES; ++k)
    if (normal[k].v >= largest.v) last = k;               /* the last sample of largest */
  u_peak = constant(last >= 0 ? u[last] : 0);
  y_peak = last >= 0 ? dfmax(ground[last], chord[last]) : constant(0);
  /* two lines from the ends through the peak (eq 2.54), raised onto the terrain (eq 2.55) */
  for (k = 0; k < SAMPLES; ++k) {
    dual line = u[k] <= u_peak.v
      ? add(P.y, dvd(scale(u[k], sub(y_peak, P.y)), u_peak))
      : add(y_peak, dvd(scale(u[k] - u_peak.v, sub(Q.y, y_peak)), constant(1 - u_peak.v)));
    track[k] = dfmax(ground[k], line);
  }
  /* the polyline's length (eq 2.56) and its end pieces' directions, into the span */
  o.length = constant(0);
  xs_prev = P.x; ys_prev = P.y;
  for (k = 0; k <= SAMPLES; ++k) {
    dual xs = k < SAMPLES ? x[k] : Q.x, ys = k < SAMPLES ? track[k] : Q.y;
    piece_len = dsqrt(add(sq(sub(xs, xs_prev)), sq(sub(ys, ys_prev))));
    o.length = k == 0 ? piece_len : add(o.length, piece_len);
    if (k == 0) o.leaving_P = pt_div(pt(sub(xs, xs_prev), sub(ys, ys_prev)), piece_len);
    if (k == SAMPLES) o.leaving_Q = pt_div(pt(sub(xs_prev, xs), sub(ys_prev, ys)), piece_len);
    xs_prev = xs; ys_prev = ys;
  }
  o.peak = pt(add(P.x, mul(u_peak, dx_span)), y_peak);
  x_mid = scale(0.5, add(P.x, Q.x));
  line_mid = u_peak.v >= 0.5
    ? add(P.y, dvd(scale(0.5, sub(y_peak, P.y)), u_peak))
    : add(y_peak, dvd(scale(0.5 - u_peak.v, sub(Q.y, y_peak)), constant(1 - u_peak.v)));
  o.middle = pt(x_mid, dfmax(height(x_mid, piece), line_mid));
  return o;
}

/* _bridged: the pull direction at a span end (sec 4.2.2.3) */
static point bridged(point center, dual radius, point middle, point end_piece, dual deflection,
                     int middle_is_ahead) {
  point touch, n, towards, blend;
  dual weight;
  if (middle_is_ahead) tangent(center, radius, middle, constant(0), &touch, 0, &n);
  else tangent(middle, constant(0), center, radius, 0, &touch, &n);
  towards = pt_div(pt_sub(middle, touch), norm(pt_sub(middle, touch)));
  weight = dfmin(dvd(deflection, constant(BRIDGING_DEFLECTION)), constant(1));
  blend = pt_add(pt_scale(plus(1, scale(-1, weight)), towards), pt_scale(weight, end_piece));
  return pt_div(blend, norm(blend));
}

static void put(casadi_real** res, int k, casadi_int at, dual value, casadi_real* D,
                casadi_int row) {
  casadi_int j;
  if (res[k]) res[k][at] = value.v;
  if (D) for (j = 0; j < N_USED; ++j) D[j * OUT_ROWS + row] = value.d[j];
}

int LOOP(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  point centers[N_WHEELS], T1[N_WHEELS], T2[N_WHEELS], normal[N_WHEELS], pulls[N_WHEELS];
  point feeler_P[2], feeler_Q[2], feeler_peak[2];
  dual radii[N_WHEELS], wrap, length, top, feeler_deflection[2];
  casadi_real D[WITH_JACOBIAN ? N_DIR * OUT_ROWS : 1];
  casadi_real* Dw = WITH_JACOBIAN && res[11] ? D : 0;
  casadi_int i, k, piece = 0;
  (void)iw; (void)w; (void)mem;
  if (TERRAIN_MISSING) return 1;
  for (i = 0; i < N_WHEELS; ++i) {
    centers[i].x = constant(arg[0] ? arg[0][2 * i] : 0);
    centers[i].y = constant(arg[0] ? arg[0][2 * i + 1] : 0);
#if WITH_JACOBIAN
    centers[i].x.d[2 * i] = 1;
    centers[i].y.d[2 * i + 1] = 1;
#endif
    radii[i] = constant(arg[1] ? arg[1][i] : 0);
    pulls[i] = pt(constant(0), constant(0));
  }
  /* belt_path: spans and wraps; road wheels' wraps signed */
  for (i = 0; i < N_WHEELS; ++i)
    tangent(centers[i], radii[i], centers[(i + 1) % N_WHEELS], radii[(i + 1) % N_WHEELS],
            &T1[i], &T2[i], &normal[i]);
  length = constant(0);
  for (i = 0; i < N_WHEELS; ++i) {
    wrap = turn(normal[(i + N_WHEELS - 1) % N_WHEELS], normal[i], i > 0 && i < N_WHEELS - 1);
    length = i == 0 ? mul(radii[i], wrap) : add(length, mul(radii[i], wrap));
  }
  for (i = 0; i < N_WHEELS - 1; ++i) {                                  /* the spans below */
    point P = lifted(T1[i], &piece), Q = lifted(T2[i], &piece);
    span_out span = deflected(P, Q, &piece);
    length = add(length, span.length);
    if (BRIDGING) {
      pulls[i] = pt_add(pulls[i], bridged(centers[i], radii[i], span.middle, span.leaving_P,
                                          span.deflection, 1));
      pulls[i + 1] = pt_add(pulls[i + 1], bridged(centers[i + 1], radii[i + 1], span.middle,
                                                  span.leaving_Q, span.deflection, 0));
    } else {
      pulls[i] = pt_add(pulls[i], span.leaving_P);
      pulls[i + 1] = pt_add(pulls[i + 1], span.leaving_Q);
    }
    if (i == 0 || i == N_WHEELS - 2) {
      int side = i == 0;                                    /* 0 front, 1 rear (outputs' order) */
      feeler_deflection[side] = span.deflection;
      feeler_P[side] = P; feeler_Q[side] = Q; feeler_peak[side] = span.peak;
    }
  }
  {                                                      /* the upper strand, sprocket to idler */
    point strand = pt_sub(T2[N_WHEELS - 1], T1[N_WHEELS - 1]);
    top = norm(strand);
    pulls[N_WHEELS - 1] = pt_add(pulls[N_WHEELS - 1], pt_div(strand, top));
    pulls[0] = pt_add(pulls[0], pt_div(pt_sub(T1[N_WHEELS - 1], T2[N_WHEELS - 1]), top));
  }
  put(res, 0, 0, add(length, top), Dw, 0);
  put(res, 1, 0, top, Dw, 1);
  for (i = 0; i < N_WHEELS; ++i) {
    put(res, 2, 2 * i, pulls[i].x, Dw, 2 + 2 * i);
    put(res, 2, 2 * i + 1, pulls[i].y, Dw, 3 + 2 * i);
  }
  for (k = 0; k < 2; ++k) {
    casadi_int out = 3 + 4 * k, row = 2 + 2 * N_WHEELS + 7 * k;
    put(res, out, 0, feeler_deflection[k], Dw, row);
    put(res, out + 1, 0, feeler_P[k].x, Dw, row + 1);
    put(res, out + 1, 1, feeler_P[k].y, Dw, row + 2);
    put(res, out + 2, 0, feeler_Q[k].x, Dw, row + 3);
    put(res, out + 2, 1, feeler_Q[k].y, Dw, row + 4);
    put(res, out + 3, 0, feeler_peak[k].x, Dw, row + 5);
    put(res, out + 3, 1, feeler_peak[k].y, Dw, row + 6);
  }
#if WITH_JACOBIAN
  if (Dw) {                                   /* CasADi's sparsity of D, column by column */
    const casadi_int *colind = SPARSITY_D + 2, *row = SPARSITY_D + 3 + N_DIR;
    casadi_int j, nz;
    for (j = 0; j < N_DIR; ++j)
      for (nz = colind[j]; nz < colind[j + 1]; ++nz) res[11][nz] = D[j * OUT_ROWS + row[nz]];
  }
#endif
  return 0;
}

casadi_int LOOP_N_IN(void) { return 2; }
casadi_int LOOP_N_OUT(void) { return 11 + WITH_JACOBIAN; }

const casadi_int* LOOP_SPARSITY_IN(casadi_int i) { return i == 0 ? SPARSITY_PULL : SPARSITY_RADII; }

const casadi_int* LOOP_SPARSITY_OUT(casadi_int i) {
  switch (i) {
    case 2: return SPARSITY_PULL;
    case 4: case 5: case 6: case 8: case 9: case 10: return SPARSITY_PAIR;
#if WITH_JACOBIAN
    case 11: return SPARSITY_D;
#endif
    default: return SPARSITY_SCALAR;
  }
}

int LOOP_WORK(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {
  if (sz_arg) *sz_arg = 2;
  if (sz_res) *sz_res = 11 + WITH_JACOBIAN;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}
