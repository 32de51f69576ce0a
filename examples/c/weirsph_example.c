/*
 * weirsph C API example: create a simulation from a built-in scene, set the
 * inflow, advance and read the outputs, save/restore a state, handle errors,
 * and create/free handles in a loop.
 *
 *   make -C examples/c run            (after cargo build --release)
 *   ./weirsph_example [SCENE] [H_OVER_DX]     default: weir 10
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#include "weirsph.h"

#define CHECK(call)                                                            \
    do {                                                                       \
        WeirsphStatus s_ = (call);                                             \
        if (s_ != WEIRSPH_OK) {                                                \
            fprintf(stderr, "%s:%d: %s failed: %s: %s\n", __FILE__, __LINE__,  \
                    #call, weirsph_status_name((int)s_),                       \
                    weirsph_last_error(sim));                                  \
            weirsph_free(sim);                                                 \
            return 1;                                                          \
        }                                                                      \
    } while (0)

static void print_outputs(WeirsphSim *sim) {
    WeirsphOutputs o;
    if (weirsph_outputs(sim, &o) != WEIRSPH_OK) {
        fprintf(stderr, "outputs: %s\n", weirsph_last_error(sim));
        return;
    }
    printf("t = %.3f s  head = %.4f m  q_weir = %.4f m2/s  level = %.4f m  "
           "q_out = %.4f m2/s  particles = %llu  probes:",
           o.t, o.weir_head, o.weir_discharge, o.upstream_level,
           o.outflow_discharge, (unsigned long long)o.fluid_particles);
    for (size_t i = 0; i < (size_t)o.probe_count; i++) {
        double p = 0.0;
        weirsph_probe_pressure(sim, i, &p);
        printf(" %.0f Pa", p);
    }
    printf("\n");
}

/* Errors are reported by status codes, per-handle messages, and (for
 * creation) a caller buffer: no global state. */
static int demonstrate_errors(void) {
    char err[256];
    WeirsphSim *bad = NULL;
    WeirsphStatus s = weirsph_create("no-such-scene", 10.0, &bad, err, sizeof err);
    printf("create(\"no-such-scene\") -> %s: %s\n", weirsph_status_name((int)s), err);
    if (s == WEIRSPH_OK || bad != NULL) return 1;

    WeirsphSim *sim = NULL;
    if (weirsph_create("tank", 10.0, &sim, err, sizeof err) != WEIRSPH_OK) {
        fprintf(stderr, "create(tank): %s\n", err);
        return 1;
    }
    s = weirsph_set_inflow(sim, NAN, 0.5);
    printf("set_inflow(NaN) -> %s: %s\n", weirsph_status_name((int)s), weirsph_last_error(sim));
    s = weirsph_advance_to(sim, -1.0);
    printf("advance_to(-1) -> %s: %s\n", weirsph_status_name((int)s), weirsph_last_error(sim));
    double p;
    s = weirsph_probe_pressure(sim, 99, &p);
    printf("probe_pressure(99) -> %s: %s\n", weirsph_status_name((int)s), weirsph_last_error(sim));
    weirsph_free(sim);
    return 0;
}

int main(int argc, char **argv) {
    const char *scene = argc > 1 ? argv[1] : "weir";
    double h_over_dx = argc > 2 ? atof(argv[2]) : 10.0;
    char err[512];
    WeirsphSim *sim = NULL;

    printf("weirsph %s\n", weirsph_version());
    if (weirsph_create(scene, h_over_dx, &sim, err, sizeof err) != WEIRSPH_OK) {
        fprintf(stderr, "cannot create scene `%s`: %s\n", scene, err);
        return 1;
    }
    CHECK(weirsph_set_threads(sim, 2));
    double dx = 0.0;
    CHECK(weirsph_dx(sim, &dx));
    printf("scene %s, dx = %.4f m\n", scene, dx);

    /* Inflow: only scenes with an inflow boundary accept it. */
    WeirsphStatus s = weirsph_set_inflow(sim, 0.22, 0.52);
    if (s != WEIRSPH_OK)
        printf("set_inflow: %s (%s), continuing without\n", weirsph_status_name((int)s),
               weirsph_last_error(sim));

    for (int k = 1; k <= 4; k++) {
        CHECK(weirsph_advance_to(sim, 0.05 * k));
        print_outputs(sim);
    }

    /* Save the state into a caller buffer (size query first), run on, roll
     * back, and run the same interval again: bit-identical. */
    size_t size = 0;
    CHECK(weirsph_state_size(sim, &size));
    unsigned char *state = malloc(size);
    if (!state) { weirsph_free(sim); return 1; }
    size_t written = 0;
    CHECK(weirsph_save_state(sim, state, size, &written));
    CHECK(weirsph_advance_to(sim, 0.25));
    WeirsphOutputs a, b;
    CHECK(weirsph_outputs(sim, &a));
    CHECK(weirsph_restore_state(sim, state, written));
    CHECK(weirsph_advance_to(sim, 0.25));
    CHECK(weirsph_outputs(sim, &b));
    printf("state of %zu bytes: rerun %s\n", written,
           memcmp(&a, &b, sizeof a) == 0 ? "bit-identical" : "DIFFERS");
    int differs = memcmp(&a, &b, sizeof a) != 0;

    /* A second handle from the same bytes (could be another process). */
    WeirsphSim *copy = NULL;
    if (weirsph_create_from_state(state, written, &copy, err, sizeof err) != WEIRSPH_OK) {
        fprintf(stderr, "create_from_state: %s\n", err);
        free(state);
        weirsph_free(sim);
        return 1;
    }
    free(state);
    weirsph_free(copy);
    weirsph_free(sim);

    /* Many short-lived handles. */
    for (int i = 0; i < 20; i++) {
        WeirsphSim *h = NULL;
        if (weirsph_create("tank", 10.0, &h, err, sizeof err) != WEIRSPH_OK) {
            fprintf(stderr, "loop %d: %s\n", i, err);
            return 1;
        }
        if (i % 5 == 0 && weirsph_advance_to(h, 0.002) != WEIRSPH_OK) {
            fprintf(stderr, "loop %d: %s\n", i, weirsph_last_error(h));
            weirsph_free(h);
            return 1;
        }
        weirsph_free(h);
    }
    printf("20 create/free cycles done\n");

    if (demonstrate_errors() != 0) return 1;
    return differs;
}
