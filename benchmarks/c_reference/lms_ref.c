/* C reference of the equivsys MIMO LMS loop: the practical limit.
 * Same algorithm and work as the numba whole-record kernel for LMS, equation-error regressor,
 * "consistent" scaling (eqs 2.38/2.40): predict, error, update with the pre-update stores,
 * shift the stores, record alpha, beta, y_pred and error after every sample.
 * Sizes fixed at compile time: -DNN=n -DMM=m -DRR=r.  Prints the best ns/sample of thread CPU
 * time (CLOCK_THREAD_CPUTIME_ID, as time.thread_time on the Python side). bench_kernels.py
 * also builds it with -ffp-contract=off (no fused multiply-adds: the kernel's IEEE operations).
 * -DHIST=0: record y_pred and error only, not alpha and beta (the work of LMS.run with
 * history="none"; the default HIST=1 is that of history="all").
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#ifndef NN
#define NN 2
#endif
#ifndef MM
#define MM 1
#endif
#ifndef RR
#define RR 1
#endif
#ifndef HIST
#define HIST 1
#endif

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); /* CPU time: as the Python side */
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void run(long N, const double *Y, const double *U, double *ai, double *beta, double *XS,
                double *US, const double *mua, const double *mub, const double *ysr,
                const double *us, double *Ha, double *Hb, double *Hy, double *He) {
    double a[NN], b[NN][RR][MM], x[NN][RR], v[NN][MM], yp[RR], e[RR];
    for (int f = 0; f < NN; f++) a[f] = ai[f];
    for (int i = 0; i < NN; i++)
        for (int l = 0; l < RR; l++)
            for (int j = 0; j < MM; j++) b[i][l][j] = beta[(i * RR + l) * MM + j];
    for (int i = 0; i < NN; i++) {
        for (int l = 0; l < RR; l++) x[i][l] = XS[i * RR + l];
        for (int j = 0; j < MM; j++) v[i][j] = US[i * MM + j];
    }
    for (long k = 0; k < N; k++) {
        for (int l = 0; l < RR; l++) {
            double acc = 0.0;
            for (int f = 0; f < NN; f++) acc += a[f] * x[f][l];
            for (int i = 0; i < NN; i++)
                for (int j = 0; j < MM; j++) acc += b[i][l][j] * v[i][j];
            yp[l] = acc;
            e[l] = Y[k * RR + l] / ysr[l] - acc;
        }
        for (int f = 0; f < NN; f++) {
            double g = 0.0;
            for (int l = 0; l < RR; l++) g += e[l] * x[f][l];
            a[f] += 2.0 * mua[f] * g;
        }
        for (int i = 0; i < NN; i++) {
            double c = 2.0 * mub[i];
            for (int l = 0; l < RR; l++) {
                double ce = c * e[l];
                for (int j = 0; j < MM; j++) b[i][l][j] += ce * v[i][j];
            }
        }
        for (int l = 0; l < RR; l++) {
            for (int i = NN - 1; i > 0; i--) x[i][l] = x[i - 1][l];
            x[0][l] = Y[k * RR + l] / ysr[l];
        }
        for (int j = 0; j < MM; j++) {
            for (int i = NN - 1; i > 0; i--) v[i][j] = v[i - 1][j];
            v[0][j] = U[k * MM + j] / us[j];
        }
#if HIST
        for (int f = 0; f < NN; f++) Ha[k * NN + f] = a[f];
        for (int i = 0; i < NN; i++)
            for (int l = 0; l < RR; l++)
                for (int j = 0; j < MM; j++)
                    Hb[((k * NN + i) * RR + l) * MM + j] = b[i][l][j];
#endif
        for (int l = 0; l < RR; l++) {
            double y = yp[l] * ysr[l];
            Hy[k * RR + l] = y;
            He[k * RR + l] = Y[k * RR + l] - y;
        }
    }
    for (int f = 0; f < NN; f++) ai[f] = a[f];
    for (int i = 0; i < NN; i++)
        for (int l = 0; l < RR; l++)
            for (int j = 0; j < MM; j++) beta[(i * RR + l) * MM + j] = b[i][l][j];
    for (int i = 0; i < NN; i++) {
        for (int l = 0; l < RR; l++) XS[i * RR + l] = x[i][l];
        for (int j = 0; j < MM; j++) US[i * MM + j] = v[i][j];
    }
}

int main(int argc, char **argv) {
    long N = argc > 1 ? atol(argv[1]) : 200000;
    int reps = argc > 2 ? atoi(argv[2]) : 5;
    double *Y = malloc(sizeof(double) * N * RR), *U = malloc(sizeof(double) * N * MM);
    double *Ha = malloc(sizeof(double) * N * NN), *Hb = malloc(sizeof(double) * N * NN * RR * MM);
    double *Hy = malloc(sizeof(double) * N * RR), *He = malloc(sizeof(double) * N * RR);
    unsigned s = 1;
    for (long i = 0; i < N * RR; i++) { s = s * 1103515245u + 12345u; Y[i] = (s >> 8) / 16777216.0 - 0.5; }
    for (long i = 0; i < N * MM; i++) { s = s * 1103515245u + 12345u; U[i] = (s >> 8) / 16777216.0 - 0.5; }
    double mua[NN], mub[NN], ysr[RR], us[MM];
    for (int i = 0; i < NN; i++) { mua[i] = 1e-4; mub[i] = 1e-4; }
    for (int l = 0; l < RR; l++) ysr[l] = 1.0;
    for (int j = 0; j < MM; j++) us[j] = 1.0;
    double best = 1e30, chk = 0.0;
    for (int rep = 0; rep < reps; rep++) {
        double ai[NN] = {0}, beta[NN * RR * MM] = {0}, XS[NN * RR] = {0}, US[NN * MM] = {0};
        double t0 = now();
        run(N, Y, U, ai, beta, XS, US, mua, mub, ysr, us, Ha, Hb, Hy, He);
        double t = now() - t0;
        if (t < best) best = t;
        chk += ai[0] + He[N - 1];
    }
    printf("%.4f %.17g\n", best / N * 1e9, chk);
    return 0;
}
