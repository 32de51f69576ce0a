/* A minimal FMI 3.0 Co-Simulation importer for weirsph-fmi3.fmu, compiled
 * against the official FMI 3.0 headers (fmpy ships them) and loading the
 * shared library with dlopen:
 *
 *   fmi3_client UNPACKED_FMU_DIR
 *
 * Life cycle (n_face = 8 set before initialization, stop time 0.2 s),
 * ten steps of 0.01 s, the arrays p_face/z_face and the plate loads
 * (checked: finite, p_face >= 0 falling from the bed, plate_force equal to
 * the midpoint integral of p_face within 3 %), an FMU state serialized,
 * two steps, deserialized, restored and the same two steps again
 * (bit-identical plate_force), a corrupted and a truncated state refused.
 * Exit code 0 when every check passes, 1 otherwise. */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

static int failures = 0;
#define CHECK(cond, ...)                                   \
    do {                                                   \
        if (!(cond)) {                                     \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__); \
            fprintf(stderr, __VA_ARGS__);                  \
            fprintf(stderr, "\n");                         \
            failures++;                                    \
        }                                                  \
    } while (0)

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", (int)status, category, message);
}

#define N_FACE 8
enum { VR_PLATE_FORCE = 112, VR_PLATE_MOMENT = 113, VR_N_FACE = 500,
       VR_P_FACE = 150, VR_Z_FACE = 450, VR_TIME = 999 };

static char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = calloc((size_t)n + 1, 1);
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) { free(buf); buf = NULL; }
    fclose(f);
    return buf;
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 1; }

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: %s UNPACKED_FMU_DIR\n", argv[0]); return 2; }
    char path[4096], resources[4096], token[128] = {0};
    snprintf(path, sizeof path, "%s/modelDescription.xml", argv[1]);
    char *xml = read_file(path);
    if (!xml) { fprintf(stderr, "cannot read %s\n", path); return 1; }
    char *t = strstr(xml, "instantiationToken=\"");
    if (!t || sscanf(t + 20, "%127[^\"]", token) != 1) { fprintf(stderr, "no token\n"); return 1; }
    CHECK(strstr(xml, "fmiVersion=\"3.0\"") != NULL, "not an FMI 3.0 description");
    free(xml);
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/weirsph.so", argv[1]);
    snprintf(resources, sizeof resources, "%s/resources/", argv[1]);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 1; }

    LOAD(fmi3GetVersion) LOAD(fmi3InstantiateCoSimulation) LOAD(fmi3FreeInstance)
    LOAD(fmi3EnterInitializationMode) LOAD(fmi3ExitInitializationMode) LOAD(fmi3Terminate)
    LOAD(fmi3SetUInt64) LOAD(fmi3GetFloat64) LOAD(fmi3DoStep) LOAD(fmi3GetFMUState)
    LOAD(fmi3SetFMUState) LOAD(fmi3FreeFMUState) LOAD(fmi3SerializedFMUStateSize)
    LOAD(fmi3SerializeFMUState) LOAD(fmi3DeserializeFMUState) LOAD(fmi3EnterEventMode)

    CHECK(strcmp(fmi3GetVersion(), "3.0") == 0, "version %s", fmi3GetVersion());
    fmi3Instance c = fmi3InstantiateCoSimulation("client", "{wrong-token}", resources, fmi3False,
        fmi3False, fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
    CHECK(c == NULL, "a wrong token is refused");
    c = fmi3InstantiateCoSimulation("client", token, resources, fmi3False, fmi3False, fmi3False,
                                    fmi3False, NULL, 0, NULL, logger, NULL);
    if (!c) { fprintf(stderr, "instantiation failed\n"); return 1; }

    fmi3ValueReference vr_n = VR_N_FACE;
    fmi3UInt64 n_face = N_FACE;
    CHECK(fmi3SetUInt64(c, &vr_n, 1, &n_face, 1) == fmi3OK, "set n_face");
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True, 0.2) == fmi3OK, "enter init");
    fmi3Status s = fmi3ExitInitializationMode(c);
    CHECK(s == fmi3OK || s == fmi3Warning, "exit init: %d", (int)s);
    CHECK(fmi3EnterEventMode(c) == fmi3Error, "no event mode");

    fmi3Float64 t_now = 0.0, h = 0.01, last = -1.0;
    fmi3Boolean ev, term, early;
    for (int k = 0; k < 10; k++, t_now += h) {
        s = fmi3DoStep(c, t_now, h, fmi3False, &ev, &term, &early, &last);
        CHECK(s == fmi3OK && !ev && !term && !early, "step %d: %d", k, (int)s);
    }
    CHECK(fabs(last - 0.1) < 1e-12, "lastSuccessfulTime %g", last);

    /* p_face (8), z_face (8), plate_force, plate_moment, time: 19 values. */
    fmi3ValueReference vrs[5] = {VR_P_FACE, VR_Z_FACE, VR_PLATE_FORCE, VR_PLATE_MOMENT, VR_TIME};
    fmi3Float64 v[2 * N_FACE + 3];
    CHECK(fmi3GetFloat64(c, vrs, 5, v, 2 * N_FACE + 3) == fmi3OK, "get arrays");
    CHECK(fmi3GetFloat64(c, vrs, 5, v, 2 * N_FACE + 2) == fmi3Error, "nValues checked");
    CHECK(fmi3GetFloat64(c, vrs, 5, v, 2 * N_FACE + 3) == fmi3OK, "get arrays again");
    const double *p = v, *z = v + N_FACE;
    double force = v[2 * N_FACE], moment = v[2 * N_FACE + 1];
    double dz = 2.0 * z[0], integral = 0.0;
    for (int k = 0; k < N_FACE; k++) {
        CHECK(isfinite(p[k]) && p[k] >= 0.0, "p_face[%d] = %g", k, p[k]);
        if (k > 0) CHECK(p[k] < p[k - 1] + 1e-9 && fabs(z[k] - z[k - 1] - dz) < 1e-12,
                         "p_face falls with height at %d", k);
        integral += p[k] * dz;
    }
    printf("t = %.3f s: plate_force = %.2f N/m (integral of p_face %.2f), "
           "plate_moment = %.3f N m/m, p_face[0] = %.1f Pa at z = %.4f m\n",
           v[2 * N_FACE + 2], force, integral, moment, p[0], z[0]);
    CHECK(force > 0.0 && fabs(integral - force) < 0.03 * force, "force %g vs %g", force, integral);
    CHECK(moment > 0.0 && moment < force * 0.3, "moment %g (plate 0.3 m high)", moment);

    /* Serialize, step twice, deserialize, restore, step twice again. */
    fmi3FMUState st = NULL, back = NULL;
    size_t size = 0;
    CHECK(fmi3GetFMUState(c, &st) == fmi3OK, "get state");
    CHECK(fmi3SerializedFMUStateSize(c, st, &size) == fmi3OK && size > 0, "size");
    fmi3Byte *bytes = malloc(size);
    CHECK(fmi3SerializeFMUState(c, st, bytes, size) == fmi3OK, "serialize");
    fmi3ValueReference vr_f = VR_PLATE_FORCE;
    double f_a = 0.0, f_b = 1.0;
    for (int k = 0; k < 2; k++)
        fmi3DoStep(c, 0.1 + k * h, h, fmi3False, &ev, &term, &early, &last);
    fmi3GetFloat64(c, &vr_f, 1, &f_a, 1);
    CHECK(fmi3DeserializeFMUState(c, bytes, size, &back) == fmi3OK, "deserialize");
    CHECK(fmi3SetFMUState(c, back) == fmi3OK, "restore");
    for (int k = 0; k < 2; k++)
        CHECK(fmi3DoStep(c, 0.1 + k * h, h, fmi3False, &ev, &term, &early, &last) == fmi3OK,
              "step after restore");
    fmi3GetFloat64(c, &vr_f, 1, &f_b, 1);
    CHECK(f_a == f_b, "continues bit-identically: %.17g vs %.17g", f_a, f_b);

    fmi3FMUState bad = NULL;
    bytes[size / 2] ^= 0x01;
    CHECK(fmi3DeserializeFMUState(c, bytes, size, &bad) == fmi3Error && bad == NULL,
          "corrupted state refused");
    bytes[size / 2] ^= 0x01;
    CHECK(fmi3DeserializeFMUState(c, bytes, size - 1, &bad) == fmi3Error && bad == NULL,
          "truncated state refused");
    free(bytes);
    fmi3FreeFMUState(c, &st);
    fmi3FreeFMUState(c, &back);
    CHECK(fmi3Terminate(c) == fmi3OK, "terminate");
    fmi3FreeInstance(c);
    printf("fmi3_client: %s (%d failures)\n", failures ? "FAILED" : "ok", failures);
    return failures ? 1 : 0;
}
