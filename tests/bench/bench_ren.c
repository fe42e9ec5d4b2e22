/**
 * @file bench_ren.c
 * @brief Ren (2007) paper case (1.5 m/s, 1.0 s, 0.18 s, 101.7 kg, 1.78 m):
 *        wall time per local solve (median over the multistart) and in
 *        total, evaluations, and the cost of one objective + constraint +
 *        Jacobian evaluation, and the same multistart on 2 threads. Not a
 *        test: prints figures.
 *
 * Usage: bench_ren [starts] [max_evaluations]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gp_ren.h"
#include "gp_solve.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const gp_ren_input in = {1.5, 1.0, 0.18, 101.7, 1.78};
    gp_ren_model m;
    if (gp_ren_model_init(&m, &in, NULL, NULL) != GP_OK)
        return 1;
    gp_solve_options o;
    gp_solve_options_default(&o);
    o.starts = argc > 1 ? (size_t)atoi(argv[1]) : 4;
    o.max_evaluations = argc > 2 ? (unsigned)atoi(argv[2]) : 1200; /* as make validate-ren */

    /* one evaluation with everything */
    double x[GP_REN_NX], e, g[GP_REN_NX];
    gp_ren_standing(&m, NULL, x);
    for (int i = 0; i < GP_REN_NX; i++)
        if (i % GP_REN_NCOEF)
            x[i] = 0.05;
    double *c = malloc(sizeof(double) * m.n_con), *jac = malloc(sizeof(double) * m.n_con * GP_REN_NX);
    if (!c || !jac)
        return 1;
    const int reps = 50;
    double t0 = now_s();
    for (int r = 0; r < reps; r++)
        gp_ren_evaluate(&m, x, &e, g, c, jac);
    const double t_full = (now_s() - t0) / reps;
    t0 = now_s();
    for (int r = 0; r < reps; r++)
        gp_ren_evaluate(&m, x, &e, NULL, c, NULL);
    const double t_val = (now_s() - t0) / reps;
    printf("bench_ren: %zu samples, %zu constraints, 44 unknowns\n", m.opt.samples, m.n_con);
    printf("bench_ren: one evaluation: values %.2f ms, values + exact gradients %.2f ms\n",
           1e3 * t_val, 1e3 * t_full);

    gp_solve_result r;
    if (gp_solve_ren(&m, &o, &r) != GP_OK)
        return 1;
    unsigned evals = 0;
    for (size_t i = 0; i < r.n_starts; i++)
        evals += r.starts[i].evaluations;
    printf("bench_ren: paper case, %zu starts (seed %llu, <= %u evaluations each): median %.2f s per solve, "
           "total %.2f s, %.0f evaluations per solve (target: under 2 s per solve)\n",
           r.n_starts, (unsigned long long)o.seed, o.max_evaluations, r.seconds_median, r.seconds_total,
           r.n_starts ? (double)evals / (double)r.n_starts : 0.0);
    for (size_t f = 0; f < r.n_families; f++)
        printf("bench_ren: family %zu: %zu member(s), %.1f J .. %.1f J\n", f, r.families[f].members,
               r.families[f].energy_min_J, r.families[f].energy_max_J);
    if (r.best != SIZE_MAX)
        printf("bench_ren: lowest-energy feasible solution %.1f J (paper: 285.22 J)\n",
               r.starts[r.best].energy_J);
    else
        printf("bench_ren: no feasible solution within the evaluation budget\n");
    /* the same starts on two threads: the same results, in less wall time */
    gp_solve_result r2;
    o.threads = 2;
    if (gp_solve_ren(&m, &o, &r2) != GP_OK)
        return 1;
    int same = r2.n_starts == r.n_starts && r2.best == r.best && r2.n_families == r.n_families;
    for (size_t i = 0; same && i < r.n_starts; i++)
        same = memcmp(r2.starts[i].x, r.starts[i].x, sizeof r.starts[i].x) == 0;
    printf("bench_ren: paper case, the same %zu starts with 2 threads: total %.2f s (%.2fx), "
           "results %s\n",
           r2.n_starts, r2.seconds_total, r2.seconds_total > 0.0 ? r.seconds_total / r2.seconds_total : 0.0,
           same ? "identical" : "DIFFER");
    gp_solve_result_free(&r2);
    gp_solve_result_free(&r);
    free(c);
    free(jac);
    return 0;
}
