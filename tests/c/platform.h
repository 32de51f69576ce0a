/* The platform layer of the FMI 2.0 conformance client (fmi2_client.c):
 * loading a shared library and its symbols, the FMU's binaries folder, the
 * file: URI of a folder, and running a batch of work in a child process
 * with a time limit (Linux: fork + alarm; Windows: in-process). */
#ifndef WEIRSPH_TEST_PLATFORM_H
#define WEIRSPH_TEST_PLATFORM_H

#include <stdio.h>
#include <string.h>

#ifdef _WIN32
#include <fcntl.h>
#include <io.h>
#include <windows.h>
#define PLATFORM_DIR "win64"
#define LIBRARY_EXT "dll"
#else
#include <dlfcn.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#define PLATFORM_DIR "linux64"
#define LIBRARY_EXT "so"
#endif

/* Opens a shared library; NULL with the reason in err[n]. */
static void *lib_open(const char *path, char *err, size_t n) {
#ifdef _WIN32
    HMODULE h = LoadLibraryA(path);
    if (!h) snprintf(err, n, "LoadLibrary(%s) failed: error %lu", path, (unsigned long)GetLastError());
    return (void *)h;
#else
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) snprintf(err, n, "dlopen(%s) failed: %s", path, dlerror());
    return h;
#endif
}

/* The address of `name` in the library, or NULL. */
static void *lib_sym(void *lib, const char *name) {
#ifdef _WIN32
    FARPROC p = GetProcAddress((HMODULE)lib, name);
    void *q;
    memcpy(&q, &p, sizeof q);
    return q;
#else
    return dlsym(lib, name);
#endif
}

/* stdout without newline translation (the outputs of both platforms are
 * compared byte for byte). */
static void stdout_binary(void) {
#ifdef _WIN32
    _setmode(_fileno(stdout), _O_BINARY);
#endif
}

/* Writes the file: URI of folder `dir` + `/sub` into out[n]: absolute
 * paths only (`/a/b`, or `C:\a\b` / `C:/a/b` on Windows), every byte
 * outside [A-Za-z0-9/._~:-] percent-encoded. 0 on success. */
static int file_uri(const char *dir, const char *sub, char *out, size_t n) {
    char path[4096];
    size_t k = 0, i;
    if (snprintf(path, sizeof path, "%s/%s", dir, sub) >= (int)sizeof path) return -1;
    for (i = 0; path[i]; i++)
        if (path[i] == '\\') path[i] = '/';
    k = (size_t)snprintf(out, n, "file://%s", path[0] == '/' ? "" : "/");
    for (i = 0; path[i] && k + 4 < n; i++) {
        unsigned char c = (unsigned char)path[i];
        if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || strchr("/._~:-", c))
            out[k++] = (char)c;
        else
            k += (size_t)snprintf(out + k, n - k, "%%%02X", c);
    }
    if (path[i]) return -1;
    out[k] = 0;
    return 0;
}

/* Runs job(arg) in a child process (Linux) that is killed after
 * `seconds`: a crash or a hang is a failure of that batch, not the end
 * of the run. Returns the job's result (0: passed), or -1 with the
 * reason printed. On Windows the job runs in this process. */
static int run_isolated(int (*job)(void *), void *arg, unsigned seconds, const char *what) {
#ifdef _WIN32
    (void)seconds;
    (void)what;
    return job(arg);
#else
    int status = 0;
    pid_t pid;
    fflush(stdout);
    fflush(stderr);
    pid = fork();
    if (pid < 0) {
        perror("fork");
        return -1;
    }
    if (pid == 0) {
        alarm(seconds);
        _exit(job(arg) == 0 ? 0 : 1);
    }
    if (waitpid(pid, &status, 0) < 0) {
        perror("waitpid");
        return -1;
    }
    if (WIFSIGNALED(status)) {
        int sig = WTERMSIG(status);
        fprintf(stderr, "FAIL %s: child killed by signal %d%s\n", what, sig,
                sig == SIGALRM ? " (time limit: hang?)" : " (crash)");
        return -1;
    }
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : -1;
#endif
}

#endif
