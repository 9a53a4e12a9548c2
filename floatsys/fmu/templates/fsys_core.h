/* floatsys FMU core: model state, FMU life-cycle checks and the embedded solvers.
 * Shared by the FMI 2.0 and FMI 3.0 wrappers; knows nothing of either standard.
 * Everything an instance owns lives in fsys_core, so many instances can run in one process. */
#ifndef FSYS_CORE_H
#define FSYS_CORE_H

#include <stddef.h>
#include "fsys_model.h"
#include "fsys_casadi.h"

/* array sizes that are never zero (C forbids zero-length arrays) */
#define FSYS_A(n) ((n) > 0 ? (n) : 1)
#define FSYS_MAX(a, b) ((a) > (b) ? (a) : (b))
#define FSYS_MAX_STAGES 6
#define FSYS_SZ(k) FSYS_MAX(FSYS_MAX(fsys_ode_SZ_##k, fsys_output_SZ_##k), fsys_jac_SZ_##k)
#ifdef FSYS_NATIVE
/* the in-process core (floatsys.fmu.native): the model with its parameter-only and time-only
 * parts hoisted (fsys_pre / fsys_pret / fsys_odeq / fsys_outq, see
 * codegen.generate_native_casadi) */
#include "fsys_native_casadi.h"
#define FSYS_SZQ(k) FSYS_MAX(FSYS_MAX(fsys_pre_SZ_##k, fsys_pret_SZ_##k), \
                            FSYS_MAX(fsys_odeq_SZ_##k, fsys_outq_SZ_##k))
#define FSYS_SZ_ARG FSYS_MAX(FSYS_SZ(ARG), FSYS_SZQ(ARG))
#define FSYS_SZ_RES FSYS_MAX(FSYS_SZ(RES), FSYS_SZQ(RES))
#define FSYS_SZ_IW FSYS_MAX(FSYS_SZ(IW), FSYS_SZQ(IW))
#define FSYS_SZ_W FSYS_MAX(FSYS_SZ(W), FSYS_SZQ(W))
#else
#define FSYS_SZ_ARG FSYS_SZ(ARG)
#define FSYS_SZ_RES FSYS_SZ(RES)
#define FSYS_SZ_IW FSYS_SZ(IW)
#define FSYS_SZ_W FSYS_SZ(W)
#endif

enum { FSYS_OK = 0, FSYS_WARNING = 1, FSYS_DISCARD = 2, FSYS_ERROR = 3, FSYS_FATAL = 4 };

/* life-cycle modes common to FMI 2.0 and 3.0 */
enum {
    FSYS_INSTANTIATED = 0,
    FSYS_INITIALIZATION = 1,
    FSYS_STEP = 2,        /* CS: step complete / step mode; ME: event mode */
    FSYS_CONTINUOUS = 3,  /* ME: continuous-time mode */
    FSYS_TERMINATED = 4,
    FSYS_FAILED = 5       /* after an error: only reset / free / get state are allowed */
};

enum { FSYS_METHOD_ROSENBROCK = 0, FSYS_METHOD_RK4 = 1 };

/* log levels passed to the logger (mapped to FMI status by the wrapper) */
typedef void (*fsys_log_fn)(void *env, int status, const char *category, const char *message);

/* length of the GUID copy in a state ("{" 36 characters "}" and the NUL, with room) */
#define FSYS_GUID_LEN 48

/* Everything that defines the instance's state: copied by get/set FMU state and serialised.
 * The header (magic, version, size, dimensions, GUID) says which FMU and layout made it; every
 * field is checked (fsys_state_check) before a state is restored. */
typedef struct {
    unsigned int magic;       /* FSYS_STATE_MAGIC */
    unsigned int version;     /* FSYS_STATE_VERSION: the layout of this struct */
    unsigned int size;        /* sizeof(fsys_data) */
    unsigned int nx, nu, np;  /* FSYS_NX, FSYS_NU, FSYS_NP */
    char guid[FSYS_GUID_LEN]; /* FSYS_GUID of the FMU that made the state */
    double t;
    double x[FSYS_A(FSYS_NX)];
    double u[FSYS_A(FSYS_NU)];
    double p[FSYS_A(FSYS_NP)];
    double x_start[FSYS_A(FSYS_NX)];
    double rtol, atol, rk4_step;
    int method;
    int mode;
    int is_me;                /* instantiated for Model Exchange */
    double h;                 /* adaptive solver: step size to try next (0: not yet known) */
    double stats[4];          /* accepted steps, rejected steps, ode evaluations, jacobians */
} fsys_data;

typedef struct {
    fsys_data d;
    /* derived, recomputed on demand */
    double y[FSYS_A(FSYS_NY)];
    int y_valid;
#ifdef FSYS_NATIVE
    double q[FSYS_A(FSYS_NQ)]; /* fsys_pre(p) */
    double r[FSYS_A(FSYS_NR)]; /* fsys_pret(r_t, p, q) */
    double r_t;
    int q_valid;              /* 0: q and r out of date */
    int r_valid;
#endif
    /* work space */
    double fx[FSYS_A(FSYS_NX)], ft[FSYS_A(FSYS_NX)], xs[FSYS_A(FSYS_NX)], xn[FSYS_A(FSYS_NX)];
    double lw[FSYS_A(FSYS_NX)];
    double K[FSYS_MAX_STAGES][FSYS_A(FSYS_NX)];
    double J[FSYS_A(FSYS_NX * FSYS_NX)], G[FSYS_A(FSYS_NX * FSYS_NX)], Jnz[FSYS_A(FSYS_NJNZ)];
    int piv[FSYS_A(FSYS_NX)], cols[FSYS_A(FSYS_NX)];
    int lstart[FSYS_NX + 1], ustart[FSYS_NX + 1], lu_static;
    int lidx[FSYS_A(FSYS_NX * FSYS_NX)], uidx[FSYS_A(FSYS_NX * FSYS_NX)];
    const casadi_real *arg[FSYS_A(FSYS_SZ_ARG)];
    casadi_real *res[FSYS_A(FSYS_SZ_RES)];
    casadi_int iw[FSYS_A(FSYS_SZ_IW)];
    casadi_real w[FSYS_A(FSYS_SZ_W)];
    /* logging */
    fsys_log_fn log;
    void *log_env;
    int debug_logging;
    /* FSYS_LIVE_MAGIC from fsys_init until the wrapper frees the instance (cleared first), so
     * a call on a freed instance whose memory is still mapped returns an error */
    unsigned int live;
    void *registry_next;      /* the list of live instances (fsys_register) */
} fsys_core;

#define FSYS_STATE_MAGIC 0x46535953u /* "FSYS" */
#define FSYS_STATE_VERSION 2u
#define FSYS_LIVE_MAGIC 0x4c495645u  /* "LIVE" */

/* Live instances of this library: fsys_unregister returns 0 for a pointer that is not (or no
 * longer) one, without reading through it, so freeing an instance twice is caught. */
void fsys_register(fsys_core *c);
int fsys_unregister(fsys_core *c);
int fsys_is_live(const fsys_core *c);
const char *fsys_mode_name(int mode);

void fsys_init(fsys_core *c, fsys_log_fn log, void *env, int is_me);
void fsys_defaults(fsys_core *c);
void fsys_log(fsys_core *c, int status, const char *category, const char *fmt, ...);
int fsys_fail(fsys_core *c, const char *fmt, ...);
int fsys_require_mode(fsys_core *c, const char *fn, unsigned int allowed_mask);
#define FSYS_MASK(m) (1u << (m))

int fsys_set_real(fsys_core *c, unsigned int vr, double value);
int fsys_get_real(fsys_core *c, unsigned int vr, double *value);
int fsys_set_int(fsys_core *c, unsigned int vr, long long value);
int fsys_get_int(fsys_core *c, unsigned int vr, long long *value);

int fsys_enter_initialization(fsys_core *c, double start_time, int tolerance_defined, double tolerance);
int fsys_exit_initialization(fsys_core *c);
int fsys_do_step(fsys_core *c, double current_time, double step);
int fsys_terminate(fsys_core *c);
int fsys_reset(fsys_core *c);

/* Model Exchange */
int fsys_set_time(fsys_core *c, double t);
int fsys_set_states(fsys_core *c, const double *x, size_t nx);
int fsys_get_states(fsys_core *c, double *x, size_t nx);
int fsys_get_derivatives(fsys_core *c, double *dx, size_t nx);
int fsys_get_nominals(fsys_core *c, double *nominal, size_t nx);

/* FMU state: a copy of fsys_data; fsys_state_check logs (naming fn and the field) and returns
 * FSYS_ERROR unless every field of s is one this FMU could have made */
int fsys_state_check(fsys_core *c, const fsys_data *s, const char *fn);

#endif
