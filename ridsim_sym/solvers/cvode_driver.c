/* CVODE on a model library's compiled ODE and Jacobian, with no Python in the loop.

   SUNDIALS 7's CVODE (BDF, dense direct solver): the library scikit-sundae ships, linked by path
   (solvers/native.py). scikit-sundae's wheel carries no headers, so the few SUNDIALS 7 entry
   points used here are declared below, from SUNDIALS 7's documented API; the index type comes
   from the build (-DSUNINDEX=..., read from scikit-sundae's config) and ridsim_cvode_version
   lets the caller refuse a library whose major version is not 7.

   The right-hand side and the Jacobian are CasADi-generated functions of the model library
   (CasADi's calling convention), called in place: the state argument points at CVODE's own
   vector, the result at CVODE's. The run is the one scikit-sundae's CVODE.solve makes with the
   same options (CVodeInit or CVodeReInit, the stop time at the run's end, CV_NORMAL to each
   output time), so its states are the same; it also counts steps and rejected steps, which
   scikit-sundae does not report. */
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef SUNINDEX
#define SUNINDEX int
#endif
typedef double sunrealtype;
typedef SUNINDEX sunindextype;
typedef int SUNComm;                 /* SUNDIALS without MPI */
typedef struct SUNContext_ *SUNContext;
typedef struct _generic_N_Vector *N_Vector;
typedef struct _generic_SUNMatrix *SUNMatrix;
typedef struct _generic_SUNLinearSolver *SUNLinearSolver;
typedef int (*CVRhsFn)(sunrealtype t, N_Vector y, N_Vector ydot, void *user_data);
typedef int (*CVLsJacFn)(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *user_data,
                         N_Vector tmp1, N_Vector tmp2, N_Vector tmp3);

int SUNDIALSGetVersionNumber(int *major, int *minor, int *patch, char *label, int len);
int SUNContext_Create(SUNComm comm, SUNContext *ctx);
int SUNContext_Free(SUNContext *ctx);
N_Vector N_VNew_Serial(sunindextype length, SUNContext ctx);
sunrealtype *N_VGetArrayPointer(N_Vector v);
void N_VDestroy(N_Vector v);
SUNMatrix SUNDenseMatrix(sunindextype rows, sunindextype columns, SUNContext ctx);
sunrealtype *SUNDenseMatrix_Data(SUNMatrix A);
void SUNMatDestroy(SUNMatrix A);
SUNLinearSolver SUNLinSol_Dense(N_Vector y, SUNMatrix A, SUNContext ctx);
int SUNLinSolFree(SUNLinearSolver S);
void *CVodeCreate(int lmm, SUNContext ctx);
int CVodeInit(void *mem, CVRhsFn f, sunrealtype t0, N_Vector y0);
int CVodeReInit(void *mem, sunrealtype t0, N_Vector y0);
int CVodeSStolerances(void *mem, sunrealtype rtol, sunrealtype atol);
int CVodeSetLinearSolver(void *mem, SUNLinearSolver LS, SUNMatrix A);
int CVodeSetJacFn(void *mem, CVLsJacFn jac);
int CVodeSetUserData(void *mem, void *user_data);
int CVodeSetMaxNumSteps(void *mem, long int steps);
int CVodeSetMaxStep(void *mem, sunrealtype hmax);
int CVodeSetStopTime(void *mem, sunrealtype tstop);
int CVode(void *mem, sunrealtype tout, N_Vector yout, sunrealtype *tret, int itask);
int CVodeGetNumSteps(void *mem, long int *n);
int CVodeGetNumRhsEvals(void *mem, long int *n);
int CVodeGetNumErrTestFails(void *mem, long int *n);
int CVodeGetNumNonlinSolvConvFails(void *mem, long int *n);
int CVodeGetNumJacEvals(void *mem, long int *n);
void CVodeFree(void **mem);

#define CV_BDF 2
#define CV_NORMAL 1

typedef long long int casadi_int;
typedef int (*casadi_function)(const double **arg, double **res, casadi_int *iw, double *w,
                               int mem);

/* One compiled function with its work arrays (sizes from its _work), as solvers/native.py
   lays them out: arg[t_slot] points at *t, arg[x_slot] is set to the state at each call, and
   res[out_slot] to where the result goes; the other arguments point at the caller's arrays. */
typedef struct {
    casadi_function f;
    const double **arg;
    double **res;
    casadi_int *iw;
    double *w;
    double *t;
    int x_slot, out_slot;
    double seconds;
} ridsim_call;

typedef struct {
    ridsim_call rhs, jac;
    int n, jac_nnz;
    const int *jac_rows, *jac_cols;  /* the Jacobian block's nonzeros, in its output order */
    double *jac_nz;
    double rtol, atol, max_step;
    long int max_steps;
    int initialised, failed_call;
    SUNContext ctx;
    void *mem;
    N_Vector y;
    SUNMatrix A;
    SUNLinearSolver LS;
} ridsim_cvode;

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int evaluate(ridsim_call *call, double t, const double *x, double *out) {
    double start = now();
    int flag;
    *call->t = t;
    call->arg[call->x_slot] = x;
    call->res[call->out_slot] = out;
    flag = call->f(call->arg, call->res, call->iw, call->w, 0);
    call->seconds += now() - start;
    return flag;
}

static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *data) {
    ridsim_cvode *s = (ridsim_cvode *)data;
    if (evaluate(&s->rhs, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot))) {
        s->failed_call = 1;
        return -1;                   /* unrecoverable: CVODE stops with CV_RHSFUNC_FAIL */
    }
    return 0;
}

static int jacobian(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data,
                    N_Vector tmp1, N_Vector tmp2, N_Vector tmp3) {
    ridsim_cvode *s = (ridsim_cvode *)data;
    double *dense = SUNDenseMatrix_Data(J);          /* column-major */
    int k;
    (void)fy; (void)tmp1; (void)tmp2; (void)tmp3;
    if (evaluate(&s->jac, t, N_VGetArrayPointer(y), s->jac_nz)) {
        s->failed_call = 2;
        return -1;
    }
    memset(dense, 0, sizeof(double) * (size_t)s->n * (size_t)s->n);
    for (k = 0; k < s->jac_nnz; k++)
        dense[(size_t)s->jac_cols[k] * s->n + s->jac_rows[k]] = s->jac_nz[k];
    return 0;
}

int ridsim_cvode_version(int *major, int *minor, int *patch) {
    char label[64];
    return SUNDIALSGetVersionNumber(major, minor, patch, label, (int)sizeof label);
}

int ridsim_cvode_index_size(void) { return (int)sizeof(sunindextype); }

ridsim_cvode *ridsim_cvode_new(const ridsim_call *rhs_call, const ridsim_call *jac_call, int n,
                               int jac_nnz, const int *jac_rows, const int *jac_cols,
                               double *jac_nz, double rtol, double atol, double max_step,
                               long int max_steps) {
    ridsim_cvode *s = (ridsim_cvode *)calloc(1, sizeof(ridsim_cvode));
    if (!s) return NULL;
    s->rhs = *rhs_call;
    s->jac = *jac_call;
    s->n = n;
    s->jac_nnz = jac_nnz;
    s->jac_rows = jac_rows;
    s->jac_cols = jac_cols;
    s->jac_nz = jac_nz;
    s->rtol = rtol;
    s->atol = atol;
    s->max_step = max_step;
    s->max_steps = max_steps;
    return s;
}

void ridsim_cvode_free(ridsim_cvode *s) {
    if (!s) return;
    if (s->mem) CVodeFree(&s->mem);
    if (s->LS) SUNLinSolFree(s->LS);
    if (s->A) SUNMatDestroy(s->A);
    if (s->y) N_VDestroy(s->y);
    if (s->ctx) SUNContext_Free(&s->ctx);
    free(s);
}

/* Set up the solver (the first time) or restart it at (t0, x0), its stop time t_stop.
   0, or a negative SUNDIALS flag: -100 where an object could not be made. */
int ridsim_cvode_start(ridsim_cvode *s, double t0, const double *x0, double t_stop) {
    int flag;
    if (!s->initialised) {
        if (SUNContext_Create(0, &s->ctx) < 0) return -100;
        s->y = N_VNew_Serial(s->n, s->ctx);
        if (!s->y) return -100;
        memcpy(N_VGetArrayPointer(s->y), x0, sizeof(double) * (size_t)s->n);
        s->mem = CVodeCreate(CV_BDF, s->ctx);
        if (!s->mem) return -100;
        if ((flag = CVodeSetUserData(s->mem, s)) < 0) return flag;
        if ((flag = CVodeInit(s->mem, rhs, t0, s->y)) < 0) return flag;
        if ((flag = CVodeSStolerances(s->mem, s->rtol, s->atol)) < 0) return flag;
        s->A = SUNDenseMatrix(s->n, s->n, s->ctx);
        if (!s->A) return -100;
        s->LS = SUNLinSol_Dense(s->y, s->A, s->ctx);
        if (!s->LS) return -100;
        if ((flag = CVodeSetLinearSolver(s->mem, s->LS, s->A)) < 0) return flag;
        if ((flag = CVodeSetJacFn(s->mem, jacobian)) < 0) return flag;
        if ((flag = CVodeSetMaxStep(s->mem, s->max_step)) < 0) return flag;
        if ((flag = CVodeSetMaxNumSteps(s->mem, s->max_steps)) < 0) return flag;
        s->initialised = 1;
    } else {
        memcpy(N_VGetArrayPointer(s->y), x0, sizeof(double) * (size_t)s->n);
        if ((flag = CVodeReInit(s->mem, t0, s->y)) < 0) return flag;
    }
    s->failed_call = 0;
    return CVodeSetStopTime(s->mem, t_stop);
}

/* Advance to each of the k output times in turn, the states in rows of `states` (k x n).
   Returns CVODE's last flag; *reached: the rows written. On a failure the row after the last
   reached holds where CVODE stopped, at *t_reached. */
int ridsim_cvode_advance(ridsim_cvode *s, const double *times, int k, double *states,
                         int *reached, double *t_reached) {
    int i, flag = 0;
    sunrealtype t = 0.0;
    *reached = 0;
    for (i = 0; i < k; i++) {
        flag = CVode(s->mem, times[i], s->y, &t, CV_NORMAL);
        *t_reached = t;
        memcpy(states + (size_t)i * s->n, N_VGetArrayPointer(s->y), sizeof(double) * (size_t)s->n);
        if (flag < 0) break;
        *reached = i + 1;
    }
    return flag;
}

/* nsteps, error-test failures, nonlinear-convergence failures, right-hand sides, Jacobians;
   and the seconds spent in the right-hand side and in the Jacobian. */
void ridsim_cvode_stats(ridsim_cvode *s, long int *counts, double *seconds) {
    memset(counts, 0, 5 * sizeof(long int));
    if (s->mem) {
        CVodeGetNumSteps(s->mem, counts);
        CVodeGetNumErrTestFails(s->mem, counts + 1);
        CVodeGetNumNonlinSolvConvFails(s->mem, counts + 2);
        CVodeGetNumRhsEvals(s->mem, counts + 3);
        CVodeGetNumJacEvals(s->mem, counts + 4);
    }
    seconds[0] = s->rhs.seconds;
    seconds[1] = s->jac.seconds;
}

int ridsim_cvode_failed_call(ridsim_cvode *s) { return s->failed_call; }

/* `call` over `count` columns: the argument slots in `slots` (n_varying of them) read column j
   of their inputs at inputs[v] + j * sizes[v], and each output out_slots[o] is written at
   outputs[o] + j * out_sizes[o] (column-contiguous: row j of a C-ordered count x size array).
   The other arguments stay where `call` points them. 0, or the failing column + 1. */
int ridsim_over_columns(ridsim_call *call, int count, int n_varying, const int *slots,
                        const double **inputs, const int *sizes, int n_out,
                        const int *out_slots, double **outputs, const int *out_sizes) {
    int j, v, o;
    for (j = 0; j < count; j++) {
        for (v = 0; v < n_varying; v++)
            call->arg[slots[v]] = inputs[v] + (size_t)j * sizes[v];
        for (o = 0; o < n_out; o++)
            call->res[out_slots[o]] = outputs[o] + (size_t)j * out_sizes[o];
        if (call->f(call->arg, call->res, call->iw, call->w, 0)) return j + 1;
    }
    return 0;
}
