/* The step loop of cosim.master in C; see stepper.h for the contract. */
#define _POSIX_C_SOURCE 199309L
#include "stepper.h"

#include <time.h>

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void gather(const cs_block *b, const double *signals) {
    for (size_t j = 0; j < b->n_in; j++) b->in_buf[j] = signals[b->in_idx[j]];
}

static void record(const double *signals, double *row, ptrdiff_t n,
                   const ptrdiff_t *col, const ptrdiff_t *sig) {
    for (ptrdiff_t j = 0; j < n; j++) row[col[j]] = signals[sig[j]];
}

static int failed(cs_state *st, int block, int call, int status, double t) {
    st->block = block;
    st->call = call;
    st->status = status;
    st->t = t;
    return call == CS_CALLBACK ? CS_PYTHON_FAILED : CS_FMU_FAILED;
}

/* One FMU step from t: inputs in, fmi2DoStep, outputs out. Statuses above
 * fmi2Warning fail the run; a warning is the FMU's to log. */
static int step_fmu(const cs_system *sys, int i, double t, cs_state *st) {
    const cs_block *b = &sys->blocks[i];
    double t0 = sys->timing ? now() : 0.0;
    int rc;
    if (b->n_in) {
        if (!sys->jacobi) gather(b, sys->signals);
        rc = b->set_real(b->component, b->in_vr, b->n_in, b->in_buf);
        if (rc > 1) return failed(st, i, CS_SET_REAL, rc, t);
    }
    rc = b->do_step(b->component, t, b->step, 1);
    if (rc > 1) return failed(st, i, CS_DO_STEP, rc, t);
    if (b->n_out) {
        rc = b->get_real(b->component, b->out_vr, b->n_out, sys->signals + b->out_first);
        if (rc > 1) return failed(st, i, CS_GET_REAL, rc, t + b->step);
    }
    if (sys->timing) st->fmi_seconds += now() - t0;
    return CS_DONE;
}

static void step_table(const cs_block *b, ptrdiff_t k, double *signals) {
    ptrdiff_t j = k / b->ratio;
    if (j >= b->n_rows) j = b->n_rows - 1;
    const double *src = b->table + j * (ptrdiff_t)b->n_out;
    for (size_t c = 0; c < b->n_out; c++) signals[b->out_first + (ptrdiff_t)c] = src[c];
}

int cs_run(const cs_system *sys, ptrdiff_t n_steps, ptrdiff_t k_end, cs_state *st) {
    if (k_end > n_steps + 1) k_end = n_steps + 1;
    for (int i = 0; i < sys->n_blocks; i++) {
        const cs_block *b = &sys->blocks[i];
        if (b->ratio < 1 || (b->kind == CS_PYTHON && !sys->python)
            || (b->kind == CS_TABLE && b->n_rows < 1)) {
            st->block = i;
            return CS_BAD_PLAN;
        }
    }
    for (; st->k < k_end; st->k++) {
        const ptrdiff_t k = st->k;
        const double t = (double)k * sys->macro;
        const int recording = k % sys->record_every == 0;
        double *row = sys->rec + st->row * sys->n_cols;
        if (recording) {
            if (st->row >= sys->n_rows_cap) return CS_BAD_PLAN;
            sys->t_rec[st->row] = t;
            record(sys->signals, row, sys->n_before, sys->before_col, sys->before_sig);
        }
        if (k == n_steps) {  /* the end: held outputs hold on */
            if (recording) {
                record(sys->signals, row, sys->n_after, sys->after_col, sys->after_sig);
                st->row++;
            }
            continue;
        }
        if (sys->jacobi) {
            for (int i = 0; i < sys->n_blocks; i++) {
                const cs_block *b = &sys->blocks[i];
                if (b->kind == CS_FMU && k % b->ratio == 0) gather(b, sys->signals);
            }
        }
        for (int i = 0; i < sys->n_blocks; i++) {
            const cs_block *b = &sys->blocks[i];
            if (k % b->ratio) continue;
            switch (b->kind) {
            case CS_FMU: {
                int rc = step_fmu(sys, i, t, st);
                if (rc != CS_DONE) return rc;
                break;
            }
            case CS_TABLE:
                step_table(b, k, sys->signals);
                break;
            default:
                if (sys->python(i, t)) return failed(st, i, CS_CALLBACK, 0, t);
            }
        }
        if (recording) {
            record(sys->signals, row, sys->n_after, sys->after_col, sys->after_sig);
            st->row++;
        }
    }
    return CS_DONE;
}
