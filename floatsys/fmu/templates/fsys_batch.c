/* A whole run of the floatsys core in one call, for Python (ctypes): the same model, solver and
 * input hold as the FMU's doStep, without an FMI master in between. Only fsys_batch_run is
 * exported (-fvisibility=hidden for the rest). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fsys_core.h"

typedef struct {
    char *msg;
    int len;
} Capture;

static void capture(void *env, int status, const char *category, const char *message) {
    Capture *cap = (Capture *)env;
    (void)category;
    if (status >= FSYS_ERROR && cap->msg != NULL && cap->len > 0 && cap->msg[0] == '\0')
        snprintf(cap->msg, (size_t)cap->len, "%s", message);
}

/* p[np], x0[nx], tol = {rtol, atol, rk4_step}; u: n x nu (row-major, held over each step) or
 * NULL; out[nout]: indices into the outputs; y: nout x (n + 1), one row per output;
 * stats[4]: accepted, rejected, ode evaluations, jacobians. Returns 0, or 3 with the error
 * message in msg. */
__attribute__((visibility("default"))) int fsys_batch_run(
    const double *p, const double *x0, const double *tol, int method, double dt, long n,
    const double *u, const int *out, int nout, double *y, double *stats, char *msg,
    int msg_len) {
    Capture cap = {msg, msg_len};
    if (msg != NULL && msg_len > 0) msg[0] = '\0';
    fsys_core *c = malloc(sizeof *c);
    if (c == NULL) {
        if (msg != NULL && msg_len > 0) snprintf(msg, (size_t)msg_len, "out of memory");
        return FSYS_ERROR;
    }
    fsys_init(c, capture, &cap, 0);
    int status = FSYS_OK;
    for (int i = 0; i < FSYS_NP && status == FSYS_OK; ++i)
        status = fsys_set_real(c, FSYS_VR_P + (unsigned)i, p[i]);
    for (int i = 0; i < FSYS_NX && status == FSYS_OK; ++i)
        status = fsys_set_real(c, FSYS_VR_XSTART + (unsigned)i, x0[i]);
    if (status == FSYS_OK) status = fsys_set_real(c, FSYS_VR_RTOL, tol[0]);
    if (status == FSYS_OK) status = fsys_set_real(c, FSYS_VR_ATOL, tol[1]);
    if (status == FSYS_OK) status = fsys_set_real(c, FSYS_VR_RK4_STEP, tol[2]);
    if (status == FSYS_OK) status = fsys_set_int(c, FSYS_VR_METHOD, method);
    if (status == FSYS_OK) status = fsys_enter_initialization(c, 0.0, 0, 0.0);
    if (status == FSYS_OK && u != NULL)
        for (int i = 0; i < FSYS_NU && status == FSYS_OK; ++i)
            status = fsys_set_real(c, FSYS_VR_U + (unsigned)i, u[i]);
    if (status == FSYS_OK) status = fsys_exit_initialization(c);
    for (long k = 0; k <= n && status == FSYS_OK; ++k) {
        for (int j = 0; j < nout && status == FSYS_OK; ++j)
            status = fsys_get_real(c, FSYS_VR_Y + (unsigned)out[j], &y[(long)j * (n + 1) + k]);
        if (k == n || status != FSYS_OK) break;
        if (u != NULL)
            for (int i = 0; i < FSYS_NU && status == FSYS_OK; ++i)
                status = fsys_set_real(c, FSYS_VR_U + (unsigned)i, u[k * FSYS_NU + i]);
        if (status == FSYS_OK) status = fsys_do_step(c, (double)k * dt, dt);
    }
    memcpy(stats, c->d.stats, sizeof c->d.stats);
    free(c);
    return status == FSYS_OK ? 0 : FSYS_ERROR;
}
