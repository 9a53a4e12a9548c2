/* floatsys FMU core: variables, life cycle and the embedded solvers (see fsys_core.h). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define FSYS_MODEL_DATA
#include "fsys_core.h"

static const char *mode_name[] = {"instantiated", "initialization mode", "step/event mode",
                                  "continuous-time mode", "terminated", "error"};

const char *fsys_mode_name(int mode) {
    if (mode < 0 || mode > FSYS_FAILED) return "an unknown mode";
    return mode_name[mode];
}

/* ---------------------------------------------------------------- live instances */

#if defined(__GNUC__) || defined(__clang__)
static char registry_lock;
#define REGISTRY_LOCK() while (__atomic_test_and_set(&registry_lock, __ATOMIC_ACQUIRE)) {}
#define REGISTRY_UNLOCK() __atomic_clear(&registry_lock, __ATOMIC_RELEASE)
#else /* other compilers: instantiate and free must then not run concurrently */
#define REGISTRY_LOCK() ((void)0)
#define REGISTRY_UNLOCK() ((void)0)
#endif
static fsys_core *registry_head;

void fsys_register(fsys_core *c) {
    REGISTRY_LOCK();
    c->registry_next = registry_head;
    registry_head = c;
    REGISTRY_UNLOCK();
}

int fsys_unregister(fsys_core *c) {
    int found = 0;
    REGISTRY_LOCK();
    /* only pointers on the list are read through: a stale c is compared, never dereferenced */
    for (fsys_core **q = &registry_head; *q != NULL; q = (fsys_core **)&(*q)->registry_next)
        if (*q == c) {
            *q = (fsys_core *)c->registry_next;
            c->live = 0;
            found = 1;
            break;
        }
    REGISTRY_UNLOCK();
    return found;
}

int fsys_is_live(const fsys_core *c) { return c != NULL && c->live == FSYS_LIVE_MAGIC; }

#ifdef FSYS_NATIVE
/* q = fsys_pre(p) after a parameter changed, and r = fsys_pret(t, p, q) when t is not the
 * time of the last r (the cache only saves work: r is a function of t, p and q). Called
 * before the arguments of the model Function are set, as it uses the same work space. */
static int update_qr(fsys_core *c, double t) {
    if (!c->q_valid) {
        c->arg[0] = c->d.p;
        c->res[0] = c->q;
        if (fsys_pre(c->arg, c->res, c->iw, c->w, 0) != 0) return 1;
        c->q_valid = 1;
        c->r_valid = 0;
    }
    if (!c->r_valid || t != c->r_t) {
        c->arg[0] = &t;
        c->arg[1] = c->d.p;
        c->arg[2] = c->q;
        c->res[0] = c->r;
        if (fsys_pret(c->arg, c->res, c->iw, c->w, 0) != 0) return 1;
        c->r_t = t;
        c->r_valid = 1;
    }
    return 0;
}
#define FSYS_UPDATE_Q(c, t) update_qr(c, t)
#define FSYS_EVAL(native, fmu) \
    (c->arg[4] = c->q, c->arg[5] = c->r, native(c->arg, c->res, c->iw, c->w, 0))
#define FSYS_INVALIDATE_Q(c) ((c)->q_valid = 0)
#else
#define FSYS_UPDATE_Q(c, t) 0
#define FSYS_EVAL(native, fmu) fmu(c->arg, c->res, c->iw, c->w, 0)
#define FSYS_INVALIDATE_Q(c) ((void)0)
#endif

void fsys_log(fsys_core *c, int status, const char *category, const char *fmt, ...) {
    char msg[512];
    va_list ap;
    if (c->log == NULL) return;
    if (status < FSYS_WARNING && !c->debug_logging) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* the FMI logger treats the message as a printf format: never pass a bare '%' */
    for (char *q = msg; *q; ++q)
        if (*q == '%') *q = '#';
    c->log(c->log_env, status, category, msg);
}

int fsys_fail(fsys_core *c, const char *fmt, ...) {
    char msg[480];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fsys_log(c, FSYS_ERROR, "logStatusError", "%s", msg);
    return FSYS_ERROR;
}

int fsys_require_mode(fsys_core *c, const char *fn, unsigned int allowed_mask) {
    if (c->d.mode >= 0 && c->d.mode <= FSYS_FAILED && (allowed_mask & FSYS_MASK(c->d.mode)))
        return FSYS_OK;
    return fsys_fail(c, "%s: not allowed in %s", fn, fsys_mode_name(c->d.mode));
}

void fsys_defaults(fsys_core *c) {
    int is_me = c->d.is_me;
    memset(&c->d, 0, sizeof c->d);
    c->d.magic = FSYS_STATE_MAGIC;
    c->d.version = FSYS_STATE_VERSION;
    c->d.size = (unsigned int)sizeof c->d;
    c->d.nx = FSYS_NX;
    c->d.nu = FSYS_NU;
    c->d.np = FSYS_NP;
    snprintf(c->d.guid, sizeof c->d.guid, "%s", FSYS_GUID);
    c->d.is_me = is_me;
    memcpy(c->d.p, fsys_p_start, sizeof c->d.p);
    memcpy(c->d.x_start, fsys_x_start, sizeof c->d.x_start);
    memcpy(c->d.x, fsys_x_start, sizeof c->d.x);
    memcpy(c->d.u, fsys_u_start, sizeof c->d.u);
    c->d.rtol = FSYS_RTOL_DEFAULT;
    c->d.atol = FSYS_ATOL_DEFAULT;
    c->d.rk4_step = FSYS_RK4_STEP_DEFAULT;
    c->d.method = FSYS_METHOD_DEFAULT;
    c->d.mode = FSYS_INSTANTIATED;
    c->y_valid = 0;
    FSYS_INVALIDATE_Q(c);
}

void fsys_init(fsys_core *c, fsys_log_fn log, void *env, int is_me) {
    memset(c, 0, sizeof *c);
    c->log = log;
    c->log_env = env;
    c->d.is_me = is_me;
    c->live = FSYS_LIVE_MAGIC;
    fsys_defaults(c);
}

/* ---------------------------------------------------------------- CasADi calls */

static int call_ode(fsys_core *c, double t, const double *x, double *dx) {
    if (FSYS_UPDATE_Q(c, t) != 0) return 1;
    c->arg[0] = &t;
    c->arg[1] = x;
    c->arg[2] = c->d.u;
    c->arg[3] = c->d.p;
    c->res[0] = dx;
    c->d.stats[2] += 1;
    return FSYS_EVAL(fsys_odeq, fsys_ode);
}

static int call_jac(fsys_core *c, double t, const double *x) {
    c->arg[0] = &t;
    c->arg[1] = x;
    c->arg[2] = c->d.u;
    c->arg[3] = c->d.p;
    c->res[0] = c->Jnz;
    c->res[1] = c->ft;
    c->d.stats[3] += 1;
    if (fsys_jac(c->arg, c->res, c->iw, c->w, 0) != 0) return 1;
    /* scatter the structural nonzeros; the other entries of J stay the zeros of fsys_init */
    for (int q = 0; q < FSYS_NJNZ; ++q) c->J[fsys_lu_jnz_src[q]] = c->Jnz[q];
    return 0;
}

static int update_outputs(fsys_core *c) {
    if (c->y_valid) return FSYS_OK;
    if (FSYS_UPDATE_Q(c, c->d.t) != 0) return fsys_fail(c, "parameter evaluation failed");
    c->arg[0] = &c->d.t;
    c->arg[1] = c->d.x;
    c->arg[2] = c->d.u;
    c->arg[3] = c->d.p;
    c->res[0] = c->y;
    if (FSYS_EVAL(fsys_outq, fsys_output) != 0)
        return fsys_fail(c, "output evaluation failed at t = %g", c->d.t);
    c->y_valid = 1;
    return FSYS_OK;
}

static int all_finite(const double *v, int n) {
    for (int i = 0; i < n; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

static int jac_finite(const fsys_core *c) { return all_finite(c->Jnz, FSYS_NJNZ); }

/* ---------------------------------------------------------------- variables */

static int settable_parameter(fsys_core *c, const char *what, int tunable) {
    unsigned int m = FSYS_MASK(FSYS_INSTANTIATED) | FSYS_MASK(FSYS_INITIALIZATION);
    if (tunable) m |= FSYS_MASK(FSYS_STEP);
    return fsys_require_mode(c, what, m);
}

int fsys_set_real(fsys_core *c, unsigned int vr, double v) {
    if (c->d.mode == FSYS_FAILED || c->d.mode == FSYS_TERMINATED)
        return fsys_require_mode(c, "setReal", 0);
    if (!isfinite(v)) return fsys_fail(c, "setReal: value reference %u: value is not finite", vr);
    if (vr >= FSYS_VR_P && vr < FSYS_VR_P + FSYS_NP) {
        unsigned int i = vr - FSYS_VR_P;
        char what[300];
        snprintf(what, sizeof what, "setReal of %s", fsys_p_name[i]);
        if (settable_parameter(c, what, 1) != FSYS_OK) return FSYS_ERROR;
        if (v < fsys_p_min[i] || v > fsys_p_max[i])
            return fsys_fail(c, "%s = %g is outside its range [%g, %g]", fsys_p_name[i], v,
                             fsys_p_min[i], fsys_p_max[i]);
        double old = c->d.p[i];
        c->d.p[i] = v;
        FSYS_INVALIDATE_Q(c);
        /* after initialisation a new value must leave the right-hand side finite (a zero wave
         * period, say, that the bounds did not exclude) */
        if (c->d.mode == FSYS_STEP &&
            (call_ode(c, c->d.t, c->d.x, c->fx) != 0 || !all_finite(c->fx, FSYS_NX))) {
            c->d.p[i] = old;
            FSYS_INVALIDATE_Q(c);
            return fsys_fail(c, "%s = %g makes the model right-hand side non-finite; value "
                                "rejected", fsys_p_name[i], v);
        }
    } else if (vr >= FSYS_VR_XSTART && vr < FSYS_VR_XSTART + FSYS_NX) {
        unsigned int i = vr - FSYS_VR_XSTART;
        char what[300];
        snprintf(what, sizeof what, "setReal of %s_start", fsys_x_name[i]);
        if (settable_parameter(c, what, 0) != FSYS_OK) return FSYS_ERROR;
        c->d.x_start[i] = v;
        c->d.x[i] = v;
    } else if (vr == FSYS_VR_RTOL || vr == FSYS_VR_ATOL) {
        if (settable_parameter(c, "solver tolerance", 1) != FSYS_OK) return FSYS_ERROR;
        if (!(v > 0.0 && v < 1.0))
            return fsys_fail(c, "solver.%s = %g must lie in (0, 1)",
                             vr == FSYS_VR_RTOL ? "rtol" : "atol", v);
        if (vr == FSYS_VR_RTOL) c->d.rtol = v; else c->d.atol = v;
    } else if (vr == FSYS_VR_RK4_STEP) {
        if (settable_parameter(c, "solver.rk4_step", 1) != FSYS_OK) return FSYS_ERROR;
        if (!(v > 0.0)) return fsys_fail(c, "solver.rk4_step = %g must be positive", v);
        c->d.rk4_step = v;
    } else if (vr >= FSYS_VR_U && vr < FSYS_VR_U + FSYS_NU) {
        c->d.u[vr - FSYS_VR_U] = v;
    } else if (vr < FSYS_VR_END && vr != FSYS_VR_METHOD) {
        return fsys_fail(c, "setReal: value reference %u is not an input or parameter", vr);
    } else {
        return fsys_fail(c, "setReal: unknown value reference %u", vr);
    }
    c->y_valid = 0;
    return FSYS_OK;
}

int fsys_get_real(fsys_core *c, unsigned int vr, double *v) {
    if (vr == FSYS_VR_TIME) {
        *v = c->d.t;
    } else if (vr >= FSYS_VR_P && vr < FSYS_VR_P + FSYS_NP) {
        *v = c->d.p[vr - FSYS_VR_P];
    } else if (vr >= FSYS_VR_XSTART && vr < FSYS_VR_XSTART + FSYS_NX) {
        *v = c->d.x_start[vr - FSYS_VR_XSTART];
    } else if (vr == FSYS_VR_RTOL) {
        *v = c->d.rtol;
    } else if (vr == FSYS_VR_ATOL) {
        *v = c->d.atol;
    } else if (vr == FSYS_VR_RK4_STEP) {
        *v = c->d.rk4_step;
    } else if (vr >= FSYS_VR_U && vr < FSYS_VR_U + FSYS_NU) {
        *v = c->d.u[vr - FSYS_VR_U];
    } else if (vr >= FSYS_VR_Y && vr < FSYS_VR_Y + FSYS_NY) {
        if (update_outputs(c) != FSYS_OK) return FSYS_ERROR;
        *v = c->y[vr - FSYS_VR_Y];
    } else if (vr >= FSYS_VR_XLOCAL && vr < FSYS_VR_XLOCAL + FSYS_NXLOCAL) {
        *v = c->d.x[fsys_xlocal_state[vr - FSYS_VR_XLOCAL]];
    } else if (vr >= FSYS_VR_DER && vr < FSYS_VR_DER + FSYS_NX) {
        if (call_ode(c, c->d.t, c->d.x, c->fx) != 0)
            return fsys_fail(c, "ode evaluation failed at t = %g", c->d.t);
        *v = c->fx[vr - FSYS_VR_DER];
    } else {
        return fsys_fail(c, "getReal: unknown value reference %u", vr);
    }
    return FSYS_OK;
}

int fsys_set_int(fsys_core *c, unsigned int vr, long long v) {
    if (vr != FSYS_VR_METHOD) return fsys_fail(c, "setInteger: unknown value reference %u", vr);
    if (settable_parameter(c, "solver.method", 0) != FSYS_OK) return FSYS_ERROR;
    if (v != FSYS_METHOD_ROSENBROCK && v != FSYS_METHOD_RK4)
        return fsys_fail(c, "solver.method = %lld: use 0 (adaptive Rosenbrock) or 1 (RK4)", v);
    c->d.method = (int)v;
    return FSYS_OK;
}

int fsys_get_int(fsys_core *c, unsigned int vr, long long *v) {
    if (vr != FSYS_VR_METHOD) return fsys_fail(c, "getInteger: unknown value reference %u", vr);
    *v = c->d.method;
    return FSYS_OK;
}

/* ---------------------------------------------------------------- life cycle */

int fsys_enter_initialization(fsys_core *c, double start_time, int tolerance_defined,
                              double tolerance) {
    if (fsys_require_mode(c, "enterInitializationMode", FSYS_MASK(FSYS_INSTANTIATED)) != FSYS_OK)
        return FSYS_ERROR;
    if (!isfinite(start_time)) return fsys_fail(c, "start time is not finite");
    /* a tolerance from the importer tightens (never loosens) the FMU's own */
    if (tolerance_defined && tolerance > 0.0 && tolerance < c->d.rtol) c->d.rtol = tolerance;
    c->d.t = start_time;
    memcpy(c->d.x, c->d.x_start, sizeof c->d.x);
    c->d.mode = FSYS_INITIALIZATION;
    c->y_valid = 0;
    return FSYS_OK;
}

int fsys_exit_initialization(fsys_core *c) {
    if (fsys_require_mode(c, "exitInitializationMode", FSYS_MASK(FSYS_INITIALIZATION)) != FSYS_OK)
        return FSYS_ERROR;
    memcpy(c->d.x, c->d.x_start, sizeof c->d.x);
    /* a parameter set that makes the right-hand side non-finite (e.g. a zero wave period) is
     * caught here rather than deep inside the first step */
    if (call_ode(c, c->d.t, c->d.x, c->fx) != 0 || !all_finite(c->fx, FSYS_NX)) {
        c->d.mode = FSYS_FAILED;
        return fsys_fail(c, "the model right-hand side is not finite at t = %g with the given "
                            "parameters and initial state", c->d.t);
    }
    c->d.h = 0.0;
    c->d.mode = FSYS_STEP;
    c->y_valid = 0;
    return FSYS_OK;
}

int fsys_terminate(fsys_core *c) {
    if (fsys_require_mode(c, "terminate",
                          FSYS_MASK(FSYS_STEP) | FSYS_MASK(FSYS_CONTINUOUS)) != FSYS_OK)
        return FSYS_ERROR;
    fsys_log(c, FSYS_OK, "logSolver",
             "terminated at t = %g: %.0f accepted steps, %.0f rejected, %.0f ode evaluations, "
             "%.0f jacobians", c->d.t, c->d.stats[0], c->d.stats[1], c->d.stats[2], c->d.stats[3]);
    c->d.mode = FSYS_TERMINATED;
    return FSYS_OK;
}

int fsys_reset(fsys_core *c) {
    fsys_defaults(c);
    return FSYS_OK;
}

/* ---------------------------------------------------------------- linear algebra */

/* LU with threshold partial pivoting of the row-major n x n matrix a, in place; returns 1 if
 * singular. The matrix is the Rosenbrock matrix in the fill-reducing order fsys_perm (made at
 * export): the update of each row only touches the nonzero columns of the pivot row, and the
 * nonzeros of the factors are indexed (c->lidx / c->uidx) so the solves skip the zeros too.
 * The sparse structure of a multibody Jacobian (q' = v, radiation blocks) so costs little. */
static int lu_factor(fsys_core *c, int n) {
    double *a = c->G;
    int *piv = c->piv, *cols = c->cols;
    for (int k = 0; k < n; ++k) {
        int p = k;
        double big = fabs(a[k * n + k]);
        for (int i = k + 1; i < n; ++i)
            if (fabs(a[i * n + k]) > big) { big = fabs(a[i * n + k]); p = i; }
        /* keep the diagonal pivot, and so the ordering's sparsity, unless it is more than 10
         * times smaller than the largest candidate (threshold pivoting, as sparse LU codes do) */
        if (fabs(a[k * n + k]) >= 0.1 * big) p = k;
        big = fabs(a[p * n + k]);
        piv[k] = p;
        if (big == 0.0 || !isfinite(big)) return 1;
        if (p != k)
            for (int j = 0; j < n; ++j) {
                double tmp = a[k * n + j]; a[k * n + j] = a[p * n + j]; a[p * n + j] = tmp;
            }
        int m = 0;
        for (int j = k + 1; j < n; ++j)
            if (a[k * n + j] != 0.0) cols[m++] = j;
        const double inv = 1.0 / a[k * n + k];
        for (int i = k + 1; i < n; ++i) {
            double l = a[i * n + k];
            if (l == 0.0) continue;
            l *= inv;
            a[i * n + k] = l;
            for (int q = 0; q < m; ++q) a[i * n + cols[q]] -= l * a[k * n + cols[q]];
        }
    }
    int ml = 0, mu = 0;
    for (int k = 0; k < n; ++k) {
        c->lstart[k] = ml;
        c->ustart[k] = mu;
        for (int i = k + 1; i < n; ++i)
            if (a[i * n + k] != 0.0) c->lidx[ml++] = i;
        for (int j = k + 1; j < n; ++j)
            if (a[k * n + j] != 0.0) c->uidx[mu++] = j;
    }
    c->lstart[n] = ml;
    c->ustart[n] = mu;
    return 0;
}

/* The static path: the symbolic LU made at export (fsys_lu_*, diagonal pivots in the order
 * fsys_perm) factorises only the structural nonzeros, L + U with their fill. It is taken when
 * every diagonal pivot passes the same threshold test as above, which for the Rosenbrock
 * matrix I/(h g) - J is the rule; otherwise the general path runs on the full matrix. */
static int lu_factor_static(fsys_core *c, int n) {
    double *a = c->G;
    for (int k = 0; k < n; ++k) {
        const double akk = a[k * n + k];
        double big = fabs(akk);
        for (int q = fsys_lu_l_start[k]; q < fsys_lu_l_start[k + 1]; ++q)
            big = fmax(big, fabs(a[fsys_lu_l_rows[q] * n + k]));
        if (akk == 0.0 || !isfinite(big) || fabs(akk) < 0.1 * big) return 1;
        const double inv = 1.0 / akk;
        for (int q = fsys_lu_l_start[k]; q < fsys_lu_l_start[k + 1]; ++q) {
            const int i = fsys_lu_l_rows[q];
            const double l = a[i * n + k] * inv;
            a[i * n + k] = l;
            if (l != 0.0)
                for (int r = fsys_lu_u_start[k]; r < fsys_lu_u_start[k + 1]; ++r)
                    a[i * n + fsys_lu_u_cols[r]] -= l * a[k * n + fsys_lu_u_cols[r]];
        }
    }
    return 0;
}

/* G = I/(h g) - J in the order fsys_perm, factorised; returns 1 if singular */
static int prepare_matrix(fsys_core *c, double hg, int n) {
    double *a = c->G;
    for (int p = 0; p < FSYS_NPATTERN; ++p) a[fsys_lu_pattern[p]] = 0.0;
    for (int k = 0; k < n; ++k) a[k * n + k] = hg;
    for (int q = 0; q < FSYS_NJNZ; ++q) a[fsys_lu_jnz_dst[q]] -= c->J[fsys_lu_jnz_src[q]];
    if (lu_factor_static(c, n) == 0) {
        c->lu_static = 1;
        return 0;
    }
    for (int i = 0; i < n; ++i) /* general path on the full matrix; J is column-major */
        for (int j = 0; j < n; ++j)
            a[i * n + j] = (i == j ? hg : 0.0) - c->J[fsys_perm[i] + fsys_perm[j] * n];
    c->lu_static = 0;
    return lu_factor(c, n);
}

/* solve with the factors of prepare_matrix; b in the natural state order */
static void lu_solve(fsys_core *c, double *b, int n) {
    const double *a = c->G;
    double *w = c->lw;
    const int *ls = c->lu_static ? fsys_lu_l_start : c->lstart;
    const int *li = c->lu_static ? fsys_lu_l_rows : c->lidx;
    const int *us = c->lu_static ? fsys_lu_u_start : c->ustart;
    const int *ui = c->lu_static ? fsys_lu_u_cols : c->uidx;
    for (int i = 0; i < n; ++i) w[i] = b[fsys_perm[i]];
    /* all row interchanges first: lu_factor swapped whole rows, multipliers included */
    if (!c->lu_static)
        for (int k = 0; k < n; ++k)
            if (c->piv[k] != k) { double tmp = w[k]; w[k] = w[c->piv[k]]; w[c->piv[k]] = tmp; }
    for (int k = 0; k < n; ++k) {
        const double wk = w[k];
        if (wk != 0.0)
            for (int q = ls[k]; q < ls[k + 1]; ++q) w[li[q]] -= a[li[q] * n + k] * wk;
    }
    for (int i = n - 1; i >= 0; --i) {
        double s = w[i];
        for (int q = us[i]; q < us[i + 1]; ++q) s -= a[i * n + ui[q]] * w[ui[q]];
        w[i] = s / a[i * n + i];
    }
    for (int i = 0; i < n; ++i) b[fsys_perm[i]] = w[i];
}

/* ---------------------------------------------------------------- solvers */

/* RODAS4 (Hairer & Wanner 1996): 6 stages, order 4, embedded order 3, stiffly accurate,
 * L-stable. Coefficients in the transformed form (K_i = stage increments):
 *   (I/(h g) - J) K_i = f(t + alpha_i h, x + sum_j A_ij K_j) + sum_j C_ij/h K_j + h gamma_i f_t */
#define RS 6
static const double ros_g = 0.25;
static const double ros_alpha[RS] = {0.0, 0.386, 0.210, 0.630, 1.0, 1.0};
static const double ros_gamma[RS] = {0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0};
static const double ros_A[15] = {
    0.1544000000000000e+01, 0.9466785280815826, 0.2557011698983284, 0.3314825187068521e+01,
    0.2896124015972201e+01, 0.9986419139977817, 0.1221224509226641e+01, 0.6019134481288629e+01,
    0.1253708332932087e+02, -0.6878860361058950, 0.1221224509226641e+01, 0.6019134481288629e+01,
    0.1253708332932087e+02, -0.6878860361058950, 1.0};
static const double ros_C[15] = {
    -0.5668800000000000e+01, -0.2430093356833875e+01, -0.2063599157091915, -0.1073529058151375,
    -0.9594562251023355e+01, -0.2047028614809616e+02, 0.7496443313967647e+01,
    -0.1024680431464352e+02, -0.3399990352819905e+02, 0.1170890893206160e+02,
    0.8083246795921522e+01, -0.7981132988064893e+01, -0.3152159432874371e+02,
    0.1631930543123136e+02, -0.6058818238834054e+01};
static const double ros_M[RS] = {0.1221224509226641e+01, 0.6019134481288629e+01,
                                 0.1253708332932087e+02, -0.6878860361058950, 1.0, 1.0};
/* error estimate = last stage (E = [0 0 0 0 0 1]); local order of the estimator */
static const double ros_elo = 4.0;

#define FAC_MIN 0.2
#define FAC_MAX 6.0
#define FAC_SAFE 0.9
#define FAC_REJ 0.1
#define MAX_STEPS_PER_CALL 1000000L

static double error_norm(fsys_core *c, const double *x, const double *xn, const double *err) {
    double s = 0.0;
    for (int i = 0; i < FSYS_NX; ++i) {
        double sc = c->d.atol * fsys_x_nominal[i] + c->d.rtol * fmax(fabs(x[i]), fabs(xn[i]));
        double e = err[i] / sc;
        s += e * e;
    }
    s = sqrt(s / (FSYS_NX > 0 ? FSYS_NX : 1));
    return isfinite(s) ? fmax(s, 1e-10) : INFINITY;
}

static double initial_step(fsys_core *c, double span) {
    double d0 = 0.0, d1 = 0.0;
    for (int i = 0; i < FSYS_NX; ++i) {
        double sc = c->d.atol * fsys_x_nominal[i] + c->d.rtol * fabs(c->d.x[i]);
        d0 += (c->d.x[i] / sc) * (c->d.x[i] / sc);
        d1 += (c->fx[i] / sc) * (c->fx[i] / sc);
    }
    double h = (d0 < 1e-10 || d1 < 1e-10) ? 1e-6 : 0.01 * sqrt(d0 / d1);
    return fmin(h, span);
}

/* Integrate from c->d.t to t_end with inputs held; adaptive RODAS4. */
static int rosenbrock(fsys_core *c, double t_end) {
    const int n = FSYS_NX;
    double *x = c->d.x;
    long steps = 0;
    if (n == 0) { c->d.t = t_end; return FSYS_OK; }
    if (call_ode(c, c->d.t, x, c->fx) != 0 || !all_finite(c->fx, n))
        return fsys_fail(c, "ode right-hand side not finite at t = %g", c->d.t);
    double h = c->d.h > 0.0 ? c->d.h : initial_step(c, t_end - c->d.t);
    int reject_last = 0, reject_more = 0;
    while (c->d.t < t_end) {
        double t = c->d.t, remaining = t_end - t;
        if (++steps > MAX_STEPS_PER_CALL)
            return fsys_fail(c, "more than %ld internal steps in one call at t = %g", MAX_STEPS_PER_CALL, t);
        double h_wanted = h;
        int last = 0;
        if (h >= remaining * (1.0 - 1e-12)) { h = remaining; last = 1; }
        if (steps > 1 && (call_ode(c, t, x, c->fx) != 0 || !all_finite(c->fx, n)))
            return fsys_fail(c, "ode right-hand side not finite at t = %g", t);
        if (call_jac(c, t, x) != 0 || !jac_finite(c) || !all_finite(c->ft, n))
            return fsys_fail(c, "jacobian not finite at t = %g", t);
        for (;;) { /* until the step is accepted */
            if (!(h > 16.0 * 2.220446049250313e-16 * fmax(fabs(t), 1.0)))
                return fsys_fail(c, "step size underflow at t = %.17g (h = %g): the model is too "
                                    "stiff or not smooth for rtol = %g, atol = %g", t, h,
                                 c->d.rtol, c->d.atol);
            if (prepare_matrix(c, 1.0 / (h * ros_g), n)) { h *= 0.5; reject_last = 1; continue; }
            int ok = 1;
            for (int s = 0; s < RS && ok; ++s) {
                int base = s * (s - 1) / 2;
                double *k = c->K[s];
                if (s == 0) {
                    memcpy(k, c->fx, sizeof(double) * n);
                } else {
                    memcpy(c->xs, x, sizeof(double) * n);
                    for (int j = 0; j < s; ++j)
                        for (int i = 0; i < n; ++i) c->xs[i] += ros_A[base + j] * c->K[j][i];
                    if (call_ode(c, t + ros_alpha[s] * h, c->xs, k) != 0 || !all_finite(k, n)) {
                        ok = 0;
                        break;
                    }
                    for (int j = 0; j < s; ++j)
                        for (int i = 0; i < n; ++i) k[i] += ros_C[base + j] / h * c->K[j][i];
                }
                if (ros_gamma[s] != 0.0)
                    for (int i = 0; i < n; ++i) k[i] += h * ros_gamma[s] * c->ft[i];
                lu_solve(c, k, n);
            }
            double err = INFINITY;
            if (ok) {
                for (int i = 0; i < n; ++i) {
                    double v = x[i];
                    for (int s = 0; s < RS; ++s) v += ros_M[s] * c->K[s][i];
                    c->xn[i] = v;
                }
                err = error_norm(c, x, c->xn, c->K[RS - 1]);
            }
            double fac = isfinite(err) ? fmin(FAC_MAX, fmax(FAC_MIN, FAC_SAFE / pow(err, 1.0 / ros_elo)))
                                       : FAC_REJ;
            double h_new = h * fac;
            if (err <= 1.0) {
                memcpy(x, c->xn, sizeof(double) * n);
                c->d.t = last ? t_end : t + h;
                c->d.stats[0] += 1;
                if (reject_last) h_new = fmin(h_new, h);
                /* a step shortened to land on t_end says nothing against the longer step */
                if (last && h < h_wanted) h_new = fmax(h_new, h_wanted);
                reject_last = reject_more = 0;
                h = h_new;
                break;
            }
            c->d.stats[1] += 1;
            if (reject_more) h_new = h * FAC_REJ;
            reject_more = reject_last;
            reject_last = 1;
            last = 0;
            h_wanted = 0.0;
            h = h_new;
        }
    }
    c->d.h = h;
    return FSYS_OK;
}

/* RK4 steps of one communication step: equal steps no longer than rk4_step (as a double,
 * so that a huge count is seen before it is converted) */
static double rk4_steps(const fsys_core *c, double span) {
    double m = ceil(span / c->d.rk4_step - 1e-9);
    return m < 1.0 ? 1.0 : m;
}

/* classical fixed-step RK4 (rk4_steps steps); the state and time advance step by step, so a
 * failure leaves the last finite state and its time */
static int rk4(fsys_core *c, double t_end) {
    const int n = FSYS_NX;
    double t0 = c->d.t, span = t_end - t0;
    long m = (long)rk4_steps(c, span);
    double h = span / (double)m;
    double *x = c->d.x;
    for (long s = 0; s < m; ++s) {
        double t = t0 + s * h;
        double *k1 = c->K[0], *k2 = c->K[1], *k3 = c->K[2], *k4 = c->K[3];
        int bad = call_ode(c, t, x, k1);
        for (int i = 0; i < n; ++i) c->xs[i] = x[i] + 0.5 * h * k1[i];
        bad |= call_ode(c, t + 0.5 * h, c->xs, k2);
        for (int i = 0; i < n; ++i) c->xs[i] = x[i] + 0.5 * h * k2[i];
        bad |= call_ode(c, t + 0.5 * h, c->xs, k3);
        for (int i = 0; i < n; ++i) c->xs[i] = x[i] + h * k3[i];
        bad |= call_ode(c, t + h, c->xs, k4);
        for (int i = 0; i < n; ++i)
            c->xn[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if (bad || !all_finite(c->xn, n))
            return fsys_fail(c, "RK4 step at t = %g gave a non-finite state: reduce solver.rk4_step "
                                "(%g s) or use the adaptive solver", t, c->d.rk4_step);
        memcpy(x, c->xn, sizeof(double) * n);
        c->d.stats[0] += 1;
        c->d.t = s + 1 == m ? t_end : t0 + (s + 1) * h;
    }
    return FSYS_OK;
}

int fsys_do_step(fsys_core *c, double current_time, double step) {
    if (fsys_require_mode(c, "doStep", FSYS_MASK(FSYS_STEP)) != FSYS_OK) return FSYS_ERROR;
    if (c->d.is_me) return fsys_fail(c, "doStep: instance was created for Model Exchange");
    if (!(step > 0.0) || !isfinite(step))
        return fsys_fail(c, "doStep: communication step size %g must be positive and finite", step);
    if (!isfinite(current_time) ||
        fabs(current_time - c->d.t) > 1e-9 * fmax(1.0, fabs(c->d.t)) + 1e-12)
        return fsys_fail(c, "doStep: communication point %.17g differs from the FMU time %.17g",
                         current_time, c->d.t);
    if (!all_finite(c->d.u, FSYS_NU)) return fsys_fail(c, "doStep: an input is not finite");
    if (c->d.method == FSYS_METHOD_RK4 && !(rk4_steps(c, step) <= (double)MAX_STEPS_PER_CALL))
        return fsys_fail(c, "doStep: %g s in RK4 steps of solver.rk4_step = %g s would take %.3g "
                            "steps, more than %ld in one call: raise solver.rk4_step or shorten "
                            "the communication step", step, c->d.rk4_step,
                         rk4_steps(c, step), MAX_STEPS_PER_CALL);
    double t_end = current_time + step;
    int status = c->d.method == FSYS_METHOD_RK4 ? rk4(c, t_end) : rosenbrock(c, t_end);
    c->y_valid = 0;
    if (status != FSYS_OK) {
        c->d.mode = FSYS_FAILED;
        return status;
    }
    c->d.t = t_end;
    return FSYS_OK;
}

/* ---------------------------------------------------------------- Model Exchange */

int fsys_set_time(fsys_core *c, double t) {
    if (fsys_require_mode(c, "setTime", FSYS_MASK(FSYS_STEP) | FSYS_MASK(FSYS_CONTINUOUS) |
                                             FSYS_MASK(FSYS_INITIALIZATION)) != FSYS_OK)
        return FSYS_ERROR;
    if (!isfinite(t)) return fsys_fail(c, "setTime: time is not finite");
    c->d.t = t;
    c->y_valid = 0;
    return FSYS_OK;
}

int fsys_set_states(fsys_core *c, const double *x, size_t nx) {
    if (fsys_require_mode(c, "setContinuousStates",
                          FSYS_MASK(FSYS_STEP) | FSYS_MASK(FSYS_CONTINUOUS)) != FSYS_OK)
        return FSYS_ERROR;
    if (nx != FSYS_NX) return fsys_fail(c, "setContinuousStates: nx = %zu, expected %d", nx, FSYS_NX);
    if (x == NULL && nx > 0) return fsys_fail(c, "setContinuousStates: NULL array argument");
    if (!all_finite(x, (int)nx)) return fsys_fail(c, "setContinuousStates: a state is not finite");
    memcpy(c->d.x, x, sizeof(double) * nx);
    c->y_valid = 0;
    return FSYS_OK;
}

int fsys_get_states(fsys_core *c, double *x, size_t nx) {
    if (nx != FSYS_NX) return fsys_fail(c, "getContinuousStates: nx = %zu, expected %d", nx, FSYS_NX);
    if (x == NULL && nx > 0) return fsys_fail(c, "getContinuousStates: NULL array argument");
    memcpy(x, c->d.x, sizeof(double) * nx);
    return FSYS_OK;
}

int fsys_get_derivatives(fsys_core *c, double *dx, size_t nx) {
    if (nx != FSYS_NX) return fsys_fail(c, "getDerivatives: nx = %zu, expected %d", nx, FSYS_NX);
    if (nx == 0) return FSYS_OK;
    if (dx == NULL) return fsys_fail(c, "getDerivatives: NULL array argument");
    if (call_ode(c, c->d.t, c->d.x, dx) != 0 || !all_finite(dx, (int)nx))
        return fsys_fail(c, "ode right-hand side not finite at t = %g", c->d.t);
    return FSYS_OK;
}

int fsys_get_nominals(fsys_core *c, double *nominal, size_t nx) {
    if (nx != FSYS_NX) return fsys_fail(c, "getNominals: nx = %zu, expected %d", nx, FSYS_NX);
    if (nominal == NULL && nx > 0) return fsys_fail(c, "getNominals: NULL array argument");
    memcpy(nominal, fsys_x_nominal, sizeof(double) * nx);
    return FSYS_OK;
}

/* ---------------------------------------------------------------- FMU state */

/* the GUID must fit the copy in fsys_data, or no state would ever match */
typedef char fsys_guid_fits[sizeof(FSYS_GUID) <= FSYS_GUID_LEN ? 1 : -1];

static int finite_vector(fsys_core *c, const char *fn, const char *field, const double *v, int n) {
    for (int i = 0; i < n; ++i)
        if (!isfinite(v[i]))
            return fsys_fail(c, "%s: FMU state field %s[%d] is not finite", fn, field, i);
    return FSYS_OK;
}

int fsys_state_check(fsys_core *c, const fsys_data *s, const char *fn) {
    if (s->magic != FSYS_STATE_MAGIC || s->version != FSYS_STATE_VERSION ||
        s->size != sizeof(fsys_data))
        return fsys_fail(c, "%s: not an FMU state of this FMU version (header 0x%08x, layout %u, "
                            "%u bytes; expected 0x%08x, %u, %u)", fn, s->magic, s->version,
                         s->size, FSYS_STATE_MAGIC, FSYS_STATE_VERSION,
                         (unsigned int)sizeof(fsys_data));
    if (s->nx != FSYS_NX || s->nu != FSYS_NU || s->np != FSYS_NP ||
        memchr(s->guid, '\0', sizeof s->guid) == NULL || strcmp(s->guid, FSYS_GUID) != 0)
        return fsys_fail(c, "%s: the FMU state was made by another FMU (its GUID or its sizes, "
                            "%u states, %u inputs, %u parameters, differ from this FMU's %d, %d, "
                            "%d)", fn, s->nx, s->nu, s->np, FSYS_NX, FSYS_NU, FSYS_NP);
    if (s->is_me != 0 && s->is_me != 1)
        return fsys_fail(c, "%s: FMU state field is_me = %d is not 0 or 1", fn, s->is_me);
    if (s->is_me != c->d.is_me)
        return fsys_fail(c, "%s: the FMU state was made by a %s instance, this one is %s", fn,
                         s->is_me ? "Model Exchange" : "Co-Simulation",
                         c->d.is_me ? "Model Exchange" : "Co-Simulation");
    if (s->mode < FSYS_INSTANTIATED || s->mode > FSYS_FAILED ||
        (s->mode == FSYS_CONTINUOUS && !s->is_me))
        return fsys_fail(c, "%s: FMU state field mode = %d is not a mode of a %s instance", fn,
                         s->mode, s->is_me ? "Model Exchange" : "Co-Simulation");
    if (s->method != FSYS_METHOD_ROSENBROCK && s->method != FSYS_METHOD_RK4)
        return fsys_fail(c, "%s: FMU state field solver.method = %d: not 0 (adaptive Rosenbrock) "
                            "or 1 (RK4)", fn, s->method);
    if (!(s->rtol > 0.0 && s->rtol < 1.0))
        return fsys_fail(c, "%s: FMU state field solver.rtol = %g is not in (0, 1)", fn, s->rtol);
    if (!(s->atol > 0.0 && s->atol < 1.0))
        return fsys_fail(c, "%s: FMU state field solver.atol = %g is not in (0, 1)", fn, s->atol);
    if (!(s->rk4_step > 0.0 && isfinite(s->rk4_step)))
        return fsys_fail(c, "%s: FMU state field solver.rk4_step = %g is not positive and finite",
                         fn, s->rk4_step);
    if (!isfinite(s->t)) return fsys_fail(c, "%s: FMU state field time = %g is not finite", fn, s->t);
    if (!(s->h >= 0.0 && isfinite(s->h)))
        return fsys_fail(c, "%s: FMU state field h (next step size) = %g is not >= 0 and finite",
                         fn, s->h);
    for (int i = 0; i < 4; ++i)
        if (!(s->stats[i] >= 0.0 && isfinite(s->stats[i])))
            return fsys_fail(c, "%s: FMU state field stats[%d] = %g is not >= 0 and finite", fn, i,
                             s->stats[i]);
    if (finite_vector(c, fn, "x", s->x, FSYS_NX) != FSYS_OK ||
        finite_vector(c, fn, "x_start", s->x_start, FSYS_NX) != FSYS_OK ||
        finite_vector(c, fn, "u", s->u, FSYS_NU) != FSYS_OK)
        return FSYS_ERROR;
    for (int i = 0; i < FSYS_NP; ++i)
        if (!(s->p[i] >= fsys_p_min[i] && s->p[i] <= fsys_p_max[i]) || !isfinite(s->p[i]))
            return fsys_fail(c, "%s: FMU state parameter %s = %g is not finite in [%g, %g]", fn,
                             fsys_p_name[i], s->p[i], fsys_p_min[i], fsys_p_max[i]);
    return FSYS_OK;
}
