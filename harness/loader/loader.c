/*
 * auvbf FMU loader: the shared library an FMI host loads (issue 20, docs/OTHER-TOOLS.md "What a host needs").
 *
 * pythonfmu's library calls the Python C API without being linked to libpython: it expects an
 * interpreter's symbols to be global in the process already (PythonFMU issues #202, #184, #110).  A
 * host that is not Python (the FMI Compliance Checker, fmusim, OMSimulator, Dymola, ...) therefore
 * fails to load it.  This library is what binaries/<platform>/<modelIdentifier>.<so|dll> now holds;
 * pythonfmu's library is kept beside it as AUVBF_INNER_NAME.  At the first fmi*Instantiate* call:
 *
 *   1. if the process already has a Python interpreter (Py_IsInitialized is a global symbol:
 *      fmpy, libcosimpy, the project's master, or an earlier FMU through this loader), that one is
 *      used;
 *   2. else libpython is loaded with global symbols: the one AUVBF_LIBPYTHON names, else the one
 *      the FMU carries (auvbf build --standalone: <this folder>/python/lib/...), else the one the
 *      FMU was built with (recorded below); its home is set (Py_SetPythonHome) to the carried
 *      interpreter's folder or to the recorded prefix, unless PYTHONHOME says otherwise;
 *   3. pythonfmu's library is loaded from this folder, and every FMI function of the standard
 *      (2.0 or 3.0: AUVBF_FMI) is forwarded to it.
 *
 * Two or more FMUs in one process share one interpreter (step 1).  Unloading: the pythonfmu
 * library that starts the interpreter is loaded with RTLD_NODELETE, so the interpreter lives until
 * the process exits (pythonfmu finalizes it then) instead of being finalized and started again at
 * every dlclose/dlopen of a host such as the Compliance Checker; every other handle is closed
 * when this library is unloaded.  Every failure is reported through the host's logger where one
 * was given (stderr otherwise), naming the library and the system's error; fmi*Instantiate* then
 * returns NULL.
 *
 * Build (harness/loader.py does this): cc -std=c99 -O2 -Wall -Wextra -fPIC -shared
 * -fvisibility=hidden -I<FMI headers> -include loader_config.h loader.c -ldl -o <id>.so, where
 * loader_config.h defines AUVBF_FMI (2 or 3), AUVBF_INNER_NAME, AUVBF_LIBPYTHON_NAME,
 * AUVBF_BUILT_LIBPYTHON and AUVBF_BUILT_HOME.  Windows: x86_64-w64-mingw32-gcc, the same file.
 */
#if !defined(_WIN32)
#define _GNU_SOURCE /* RTLD_DEFAULT, RTLD_NODELETE, dladdr */
#endif

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <wchar.h>

#if defined(_WIN32)
#include <windows.h>
#else
#include <dlfcn.h>
#include <pthread.h>
#include <sys/stat.h>
#endif

#if !defined(AUVBF_FMI) || !defined(AUVBF_INNER_NAME) || !defined(AUVBF_LIBPYTHON_NAME) || \
    !defined(AUVBF_BUILT_LIBPYTHON) || !defined(AUVBF_BUILT_HOME)
#error "build with -include loader_config.h (harness/loader.py writes it)"
#endif

#if AUVBF_FMI == 2
#include "fmi2Functions.h"
#elif AUVBF_FMI == 3
#include "fmi3Functions.h"
#else
#error "AUVBF_FMI must be 2 or 3"
#endif

#define PATH_LEN 4096
#define MSG_LEN 8192

/* ---------------------------------------------------------------- platform layer */
#if defined(_WIN32)
typedef HMODULE lib_t;
#define DIR_SEP '\\'
static SRWLOCK lock = SRWLOCK_INIT;
static void lock_take(void) { AcquireSRWLockExclusive(&lock); }
static void lock_give(void) { ReleaseSRWLockExclusive(&lock); }

static char win_error[512];
static const char *lib_error(void) {
    DWORD code = GetLastError();
    DWORD n = FormatMessageA(FORMAT_MESSAGE_FROM_SYSTEM | FORMAT_MESSAGE_IGNORE_INSERTS, NULL, code, 0, win_error,
                             (DWORD)sizeof win_error, NULL);
    if (n == 0) snprintf(win_error, sizeof win_error, "error %lu", (unsigned long)code);
    while (n > 0 && (win_error[n - 1] == '\n' || win_error[n - 1] == '\r')) win_error[--n] = '\0';
    return win_error;
}
/* Windows resolves a DLL's imports by module name: a loaded python3.dll serves every DLL, `global` is moot.
   Nothing is freed on Windows (FreeLibrary is not to be called from DllMain): every handle is pinned. */
static lib_t lib_open(const char *path, int global, int pinned) {
    (void)global;
    (void)pinned;
    return LoadLibraryExA(path, NULL, strchr(path, '\\') || strchr(path, '/') ? LOAD_WITH_ALTERED_SEARCH_PATH : 0);
}
static void *lib_sym(lib_t h, const char *name) {
    FARPROC p = GetProcAddress(h, name);
    void *v;
    memcpy(&v, &p, sizeof v);
    return v;
}
/* A handle on the interpreter's symbols if a Python is in the process (pythonfmu's DLL imports python3.dll). */
static int process_python(lib_t *scope) { return (*scope = GetModuleHandleA("python3.dll")) != NULL; }
static int file_exists(const char *path) { return GetFileAttributesA(path) != INVALID_FILE_ATTRIBUTES; }
static int self_dir(char *out, size_t n) {
    static const char anchor = 0;
    HMODULE self = NULL;
    DWORD len;
    char *slash;
    if (!GetModuleHandleExA(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS | GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT,
                            &anchor, &self))
        return 0;
    len = GetModuleFileNameA(self, out, (DWORD)n);
    if (len == 0 || len >= n) return 0;
    slash = strrchr(out, '\\');
    if (!slash) return 0;
    *slash = '\0';
    return 1;
}
static void set_env_default(const char *name, const char *value) {
    if (!getenv(name)) _putenv_s(name, value);
}
#else
typedef void *lib_t;
#define DIR_SEP '/'
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static void lock_take(void) { pthread_mutex_lock(&lock); }
static void lock_give(void) { pthread_mutex_unlock(&lock); }
static const char *lib_error(void) {
    const char *e = dlerror();
    return e ? e : "unknown error";
}
static lib_t lib_open(const char *path, int global, int pinned) {
    return dlopen(path, RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL) | (pinned ? RTLD_NODELETE : 0));
}
static void lib_close(lib_t h) { dlclose(h); }
static void *lib_sym(lib_t h, const char *name) { return dlsym(h, name); }
/* The global scope (RTLD_DEFAULT, a null handle), where a Python host's interpreter or one loaded below lives. */
static int process_python(lib_t *scope) {
    *scope = RTLD_DEFAULT;
    return dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL;
}
static int file_exists(const char *path) {
    struct stat st;
    return stat(path, &st) == 0;
}
static int self_dir(char *out, size_t n) {
    static const char anchor = 0;
    Dl_info info;
    char *slash;
    if (!dladdr(&anchor, &info) || !info.dli_fname || strlen(info.dli_fname) >= n) return 0;
    strcpy(out, info.dli_fname);
    slash = strrchr(out, '/');
    if (!slash) return 0;
    *slash = '\0';
    return 1;
}
static void set_env_default(const char *name, const char *value) { setenv(name, value, 0); }
#endif

/* ---------------------------------------------------------------- state */
static lib_t inner = NULL;    /* pythonfmu's library */
static lib_t python = NULL;   /* libpython, when this loader loaded it */
static int ready = 0;         /* inner loaded and its functions resolved */
static char message[MSG_LEN]; /* the last failure, under the lock */

/* A failure: kept in `message` for the caller to pass to the host's logger. */
static void fail(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
}

static int join(char *out, size_t n, const char *dir, const char *name) {
    int k = snprintf(out, n, "%s%c%s", dir, DIR_SEP, name);
    return k > 0 && (size_t)k < n;
}

typedef int IsInitializedFn(void);
typedef void SetPythonHomeFn(const wchar_t *);
typedef wchar_t *DecodeLocaleFn(const char *, size_t *);
typedef void RawFreeFn(void *);

static void *python_sym(lib_t lib, const char *name, const char *path) {
    void *p = lib_sym(lib, name);
    if (!p) fail("auvbf loader: %s has no symbol %s (%s): not a Python runtime", path, name, lib_error());
    return p;
}

/* Point the interpreter (not yet started) at its home; `hermetic`: ignore PYTHON* variables too. */
static int set_home(lib_t lib, const char *path, const char *home, int hermetic) {
    SetPythonHomeFn *set_home_fn;
    DecodeLocaleFn *decode;
    RawFreeFn *raw_free;
    void *p;
    wchar_t *wide;
    if (hermetic) {
        static const char *const flags[] = {"Py_IgnoreEnvironmentFlag", "Py_NoUserSiteDirectory"};
        size_t i;
        for (i = 0; i < sizeof flags / sizeof flags[0]; ++i) {
            int *flag = (int *)lib_sym(lib, flags[i]);
            if (flag) *flag = 1;
        }
    }
    p = lib_sym(lib, "Py_SetPythonHome");
    if (!p) { /* Python >= 3.13 has no Py_SetPythonHome: its environment variable says the same */
        set_env_default("PYTHONHOME", home);
        return 1;
    }
    memcpy(&set_home_fn, &p, sizeof p);
    if (!(p = python_sym(lib, "Py_DecodeLocale", path))) return 0;
    memcpy(&decode, &p, sizeof p);
    if (!(p = python_sym(lib, "PyMem_RawFree", path))) return 0;
    memcpy(&raw_free, &p, sizeof p);
    wide = decode(home, NULL);
    if (!wide) {
        fail("auvbf loader: cannot decode the Python home %s", home);
        return 0;
    }
    set_home_fn(wide); /* copies it */
    raw_free(wide);
    return 1;
}

/* Load libpython with global symbols (the process has none): AUVBF_LIBPYTHON, carried, recorded. */
static int load_python(const char *dir) {
    char carried_home[PATH_LEN], carried[PATH_LEN];
    const char *env = getenv("AUVBF_LIBPYTHON");
    const char *path, *home = NULL, *source;
    int hermetic = 0;
    int k = snprintf(carried, sizeof carried, "%s%cpython%clib%c%s", dir, DIR_SEP, DIR_SEP, DIR_SEP,
                     AUVBF_LIBPYTHON_NAME);
    if (k <= 0 || (size_t)k >= sizeof carried || !join(carried_home, sizeof carried_home, dir, "python")) {
        fail("auvbf loader: path too long: %s", dir);
        return 0;
    }
    if (env && *env) {
        path = env; /* the user's choice; PYTHONHOME, if set, is theirs too */
        source = "named by AUVBF_LIBPYTHON";
    } else if (file_exists(carried)) {
        path = carried;
        home = carried_home;
        hermetic = 1;
        source = "carried by the FMU";
    } else {
        path = AUVBF_BUILT_LIBPYTHON;
        source = "the FMU was built with";
        if (!getenv("PYTHONHOME") && AUVBF_BUILT_HOME[0] && file_exists(AUVBF_BUILT_HOME)) home = AUVBF_BUILT_HOME;
    }
    python = lib_open(path, 1, 1);
    if (!python) {
        fail("auvbf loader: cannot load the Python runtime %s (%s): %s. Set AUVBF_LIBPYTHON to a shared "
             "libpython 3 (python3 -c \"import sysconfig as s; print(s.get_config_var('LIBDIR'))\"), or use an "
             "FMU built with 'auvbf build --standalone'",
             path, source, lib_error());
        return 0;
    }
    if (!python_sym(python, "Py_IsInitialized", path)) return 0;
#if defined(_WIN32)
    { /* pythonfmu's DLL imports python3.dll, the forwarder beside python3X.dll: load it from there too */
        char abi3[PATH_LEN];
        const char *slash = strrchr(path, '\\');
        int n = slash ? snprintf(abi3, sizeof abi3, "%.*s\\python3.dll", (int)(slash - path), path) : 0;
        if (n > 0 && (size_t)n < sizeof abi3 && file_exists(abi3) && !lib_open(abi3, 1, 1)) {
            fail("auvbf loader: cannot load %s: %s", abi3, lib_error());
            return 0;
        }
    }
#endif
    return home ? set_home(python, path, home, hermetic) : 1;
}

static int python_running(lib_t scope) {
    IsInitializedFn *fn;
    void *p = lib_sym(scope, "Py_IsInitialized");
    if (!p) return 0;
    memcpy(&fn, &p, sizeof p);
    return fn();
}

static void resolve_all(void);

/* Make pythonfmu's library ready (once per load of this library); 0 with `message` set on failure. */
static int ensure_inner(void) {
    char dir[PATH_LEN], path[PATH_LEN];
    lib_t scope;
    if (ready) return 1;
    if (!self_dir(dir, sizeof dir)) {
        fail("auvbf loader: cannot find the folder of its own library");
        return 0;
    }
    if (!process_python(&scope)) {
        if (!load_python(dir)) return 0;
        scope = python;
    }
    if (!join(path, sizeof path, dir, AUVBF_INNER_NAME)) {
        fail("auvbf loader: path too long: %s", dir);
        return 0;
    }
    /* The pythonfmu library that finds no running interpreter starts one and finalizes it when it is
       unloaded: pin it, so that one interpreter serves the process until it exits. */
    inner = lib_open(path, 0, !python_running(scope));
    if (!inner) {
        fail("auvbf loader: cannot load pythonfmu's library %s: %s", path, lib_error());
        return 0;
    }
    resolve_all();
    ready = 1;
    return 1;
}

static void missing(const char *name) {
    fprintf(stderr, "auvbf loader: %s is not provided by pythonfmu's library %s\n", name, AUVBF_INNER_NAME);
}

#if !defined(_WIN32)
__attribute__((destructor)) static void unload(void) {
    /* The pinned handles stay loaded (RTLD_NODELETE); the others are released with this library. */
    if (inner) lib_close(inner);
    if (python) lib_close(python);
    inner = python = NULL;
    ready = 0;
}
#endif

/* ---------------------------------------------------------------- the forwarded functions */
#define DECLARE(ret, name, params, args) static name##TYPE *p_##name = NULL;
#define RESOLVE(ret, name, params, args)                                                                      \
    do {                                                                                                      \
        void *v = lib_sym(inner, #name);                                                                      \
        memcpy(&p_##name, &v, sizeof v);                                                                      \
    } while (0);
#define FORWARD(ret, name, params, args)                                                                      \
    ret name params {                                                                                         \
        if (!p_##name) {                                                                                      \
            missing(#name);                                                                                   \
            return STATUS_ERROR;                                                                              \
        }                                                                                                     \
        return p_##name args;                                                                                 \
    }

#if AUVBF_FMI == 2
#define STATUS_ERROR fmi2Error

/* Copy `msg` for a printf-style logger (FMI 2.0's): every '%' doubled. */
static void escape_percent(char *out, size_t n, const char *msg) {
    size_t k = 0;
    for (; *msg && k + 2 < n; ++msg) {
        if (*msg == '%') out[k++] = '%';
        out[k++] = *msg;
    }
    out[k] = '\0';
}

/* Every FMI 2.0 function that returns fmi2Status (model exchange and co-simulation). */
#define FMI2_STATUS_FUNCTIONS(X)                                                                              \
    X(fmi2Status, fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]),  \
      (c, on, n, cat))                                                                                        \
    X(fmi2Status, fmi2SetupExperiment,                                                                        \
      (fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0, fmi2Boolean stopDef, fmi2Real t1),     \
      (c, tolDef, tol, t0, stopDef, t1))                                                                      \
    X(fmi2Status, fmi2EnterInitializationMode, (fmi2Component c), (c))                                      \
    X(fmi2Status, fmi2ExitInitializationMode, (fmi2Component c), (c))                                       \
    X(fmi2Status, fmi2Terminate, (fmi2Component c), (c))                                                    \
    X(fmi2Status, fmi2Reset, (fmi2Component c), (c))                                                        \
    X(fmi2Status, fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]),    \
      (c, vr, n, v))                                                                                          \
    X(fmi2Status, fmi2GetInteger,                                                                             \
      (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]), (c, vr, n, v))             \
    X(fmi2Status, fmi2GetBoolean,                                                                             \
      (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]), (c, vr, n, v))             \
    X(fmi2Status, fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]), \
      (c, vr, n, v))                                                                                          \
    X(fmi2Status, fmi2SetReal,                                                                                \
      (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]), (c, vr, n, v))          \
    X(fmi2Status, fmi2SetInteger,                                                                             \
      (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]), (c, vr, n, v))       \
    X(fmi2Status, fmi2SetBoolean,                                                                             \
      (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]), (c, vr, n, v))       \
    X(fmi2Status, fmi2SetString,                                                                              \
      (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]), (c, vr, n, v))        \
    X(fmi2Status, fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))                              \
    X(fmi2Status, fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))                               \
    X(fmi2Status, fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))                             \
    X(fmi2Status, fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *size), (c, s, size)) \
    X(fmi2Status, fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size),      \
      (c, s, b, size))                                                                                        \
    X(fmi2Status, fmi2DeSerializeFMUstate,                                                                    \
      (fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s), (c, b, size, s))                   \
    X(fmi2Status, fmi2GetDirectionalDerivative,                                                               \
      (fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference k[], size_t nk,     \
       const fmi2Real dk[], fmi2Real du[]),                                                                   \
      (c, u, nu, k, nk, dk, du))                                                                              \
    X(fmi2Status, fmi2EnterEventMode, (fmi2Component c), (c))                                               \
    X(fmi2Status, fmi2NewDiscreteStates, (fmi2Component c, fmi2EventInfo *e), (c, e))                       \
    X(fmi2Status, fmi2EnterContinuousTimeMode, (fmi2Component c), (c))                                      \
    X(fmi2Status, fmi2CompletedIntegratorStep,                                                                \
      (fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter, fmi2Boolean *term), (c, noSet, enter, term))   \
    X(fmi2Status, fmi2SetTime, (fmi2Component c, fmi2Real t), (c, t))                                       \
    X(fmi2Status, fmi2SetContinuousStates, (fmi2Component c, const fmi2Real x[], size_t n), (c, x, n))      \
    X(fmi2Status, fmi2GetDerivatives, (fmi2Component c, fmi2Real d[], size_t n), (c, d, n))                 \
    X(fmi2Status, fmi2GetEventIndicators, (fmi2Component c, fmi2Real e[], size_t n), (c, e, n))             \
    X(fmi2Status, fmi2GetContinuousStates, (fmi2Component c, fmi2Real x[], size_t n), (c, x, n))            \
    X(fmi2Status, fmi2GetNominalsOfContinuousStates, (fmi2Component c, fmi2Real x[], size_t n), (c, x, n))  \
    X(fmi2Status, fmi2SetRealInputDerivatives,                                                                \
      (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]),  \
      (c, vr, n, o, v))                                                                                       \
    X(fmi2Status, fmi2GetRealOutputDerivatives,                                                               \
      (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]),        \
      (c, vr, n, o, v))                                                                                       \
    X(fmi2Status, fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet), (c, t, h, noSet)) \
    X(fmi2Status, fmi2CancelStep, (fmi2Component c), (c))                                                   \
    X(fmi2Status, fmi2GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *v), (c, s, v))       \
    X(fmi2Status, fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *v), (c, s, v))     \
    X(fmi2Status, fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *v), (c, s, v)) \
    X(fmi2Status, fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v), (c, s, v)) \
    X(fmi2Status, fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *v), (c, s, v))

FMI2_STATUS_FUNCTIONS(DECLARE)
static fmi2InstantiateTYPE *p_fmi2Instantiate = NULL;
static fmi2FreeInstanceTYPE *p_fmi2FreeInstance = NULL;

static void resolve_all(void) {
    RESOLVE(x, fmi2Instantiate, x, x)
    RESOLVE(x, fmi2FreeInstance, x, x)
    FMI2_STATUS_FUNCTIONS(RESOLVE)
}

FMI2_STATUS_FUNCTIONS(FORWARD)

/* Answered here: a host may ask before it instantiates (the loader has not loaded anything yet). */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    int ok;
    lock_take();
    ok = ensure_inner();
    if (ok && !p_fmi2Instantiate) fail("auvbf loader: %s has no fmi2Instantiate", AUVBF_INNER_NAME);
    ok = ok && p_fmi2Instantiate;
    if (!ok) {
        char escaped[2 * MSG_LEN];
        if (functions && functions->logger) {
            escape_percent(escaped, sizeof escaped, message);
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError", escaped);
        } else {
            fprintf(stderr, "%s\n", message);
        }
    }
    lock_give();
    if (!ok) return NULL;
    return p_fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
}

void fmi2FreeInstance(fmi2Component c) {
    if (p_fmi2FreeInstance) p_fmi2FreeInstance(c);
    else missing("fmi2FreeInstance");
}

#else /* AUVBF_FMI == 3 */
#define STATUS_ERROR fmi3Error
#define FMI3_GETSET(X, T)                                                                                     \
    X(fmi3Status, fmi3Get##T,                                                                                 \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3##T v[], size_t n), (i, vr, nvr, v, n)) \
    X(fmi3Status, fmi3Set##T,                                                                                 \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3##T v[], size_t n),               \
      (i, vr, nvr, v, n))
/* Every FMI 3.0 function that returns fmi3Status (model exchange, co-simulation, scheduled execution). */
#define FMI3_STATUS_FUNCTIONS(X)                                                                              \
    X(fmi3Status, fmi3SetDebugLogging, (fmi3Instance i, fmi3Boolean on, size_t n, const fmi3String cat[]),   \
      (i, on, n, cat))                                                                                        \
    X(fmi3Status, fmi3EnterInitializationMode,                                                                \
      (fmi3Instance i, fmi3Boolean tolDef, fmi3Float64 tol, fmi3Float64 t0, fmi3Boolean stopDef,              \
       fmi3Float64 t1),                                                                                       \
      (i, tolDef, tol, t0, stopDef, t1))                                                                      \
    X(fmi3Status, fmi3ExitInitializationMode, (fmi3Instance i), (i))                                        \
    X(fmi3Status, fmi3EnterEventMode, (fmi3Instance i), (i))                                                \
    X(fmi3Status, fmi3Terminate, (fmi3Instance i), (i))                                                     \
    X(fmi3Status, fmi3Reset, (fmi3Instance i), (i))                                                         \
    FMI3_GETSET(X, Float32)                                                                                   \
    FMI3_GETSET(X, Float64)                                                                                   \
    FMI3_GETSET(X, Int8)                                                                                      \
    FMI3_GETSET(X, UInt8)                                                                                     \
    FMI3_GETSET(X, Int16)                                                                                     \
    FMI3_GETSET(X, UInt16)                                                                                    \
    FMI3_GETSET(X, Int32)                                                                                     \
    FMI3_GETSET(X, UInt32)                                                                                    \
    FMI3_GETSET(X, Int64)                                                                                     \
    FMI3_GETSET(X, UInt64)                                                                                    \
    FMI3_GETSET(X, Boolean)                                                                                   \
    FMI3_GETSET(X, String)                                                                                    \
    X(fmi3Status, fmi3GetBinary,                                                                              \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, size_t sizes[], fmi3Binary v[], size_t n),  \
      (i, vr, nvr, sizes, v, n))                                                                              \
    X(fmi3Status, fmi3SetBinary,                                                                              \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[], const fmi3Binary v[], \
       size_t n),                                                                                             \
      (i, vr, nvr, sizes, v, n))                                                                              \
    X(fmi3Status, fmi3GetClock, (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Clock v[]),  \
      (i, vr, nvr, v))                                                                                        \
    X(fmi3Status, fmi3SetClock,                                                                               \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock v[]), (i, vr, nvr, v))      \
    X(fmi3Status, fmi3GetNumberOfVariableDependencies, (fmi3Instance i, fmi3ValueReference vr, size_t *n),   \
      (i, vr, n))                                                                                             \
    X(fmi3Status, fmi3GetVariableDependencies,                                                                \
      (fmi3Instance i, fmi3ValueReference dep, size_t ed[], fmi3ValueReference ind[], size_t ei[],            \
       fmi3DependencyKind kinds[], size_t n),                                                                 \
      (i, dep, ed, ind, ei, kinds, n))                                                                        \
    X(fmi3Status, fmi3GetFMUState, (fmi3Instance i, fmi3FMUState *s), (i, s))                               \
    X(fmi3Status, fmi3SetFMUState, (fmi3Instance i, fmi3FMUState s), (i, s))                                \
    X(fmi3Status, fmi3FreeFMUState, (fmi3Instance i, fmi3FMUState *s), (i, s))                              \
    X(fmi3Status, fmi3SerializedFMUStateSize, (fmi3Instance i, fmi3FMUState s, size_t *size), (i, s, size))  \
    X(fmi3Status, fmi3SerializeFMUState, (fmi3Instance i, fmi3FMUState s, fmi3Byte b[], size_t size),        \
      (i, s, b, size))                                                                                        \
    X(fmi3Status, fmi3DeserializeFMUState, (fmi3Instance i, const fmi3Byte b[], size_t size, fmi3FMUState *s), \
      (i, b, size, s))                                                                                        \
    X(fmi3Status, fmi3GetDirectionalDerivative,                                                               \
      (fmi3Instance i, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk,      \
       const fmi3Float64 seed[], size_t ns, fmi3Float64 sens[], size_t nsens),                                \
      (i, u, nu, k, nk, seed, ns, sens, nsens))                                                               \
    X(fmi3Status, fmi3GetAdjointDerivative,                                                                   \
      (fmi3Instance i, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk,      \
       const fmi3Float64 seed[], size_t ns, fmi3Float64 sens[], size_t nsens),                                \
      (i, u, nu, k, nk, seed, ns, sens, nsens))                                                               \
    X(fmi3Status, fmi3EnterConfigurationMode, (fmi3Instance i), (i))                                        \
    X(fmi3Status, fmi3ExitConfigurationMode, (fmi3Instance i), (i))                                         \
    X(fmi3Status, fmi3GetIntervalDecimal,                                                                     \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3Float64 iv[], fmi3IntervalQualifier q[]), \
      (i, vr, n, iv, q))                                                                                      \
    X(fmi3Status, fmi3GetIntervalFraction,                                                                    \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[],               \
       fmi3IntervalQualifier q[]),                                                                            \
      (i, vr, n, c, r, q))                                                                                    \
    X(fmi3Status, fmi3GetShiftDecimal, (fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[]), \
      (i, vr, n, s))                                                                                          \
    X(fmi3Status, fmi3GetShiftFraction,                                                                       \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[]),              \
      (i, vr, n, c, r))                                                                                       \
    X(fmi3Status, fmi3SetIntervalDecimal,                                                                     \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3Float64 iv[]), (i, vr, n, iv))      \
    X(fmi3Status, fmi3SetIntervalFraction,                                                                    \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[], const fmi3UInt64 r[]),  \
      (i, vr, n, c, r))                                                                                       \
    X(fmi3Status, fmi3SetShiftDecimal,                                                                        \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3Float64 s[]), (i, vr, n, s))        \
    X(fmi3Status, fmi3SetShiftFraction,                                                                       \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 c[], const fmi3UInt64 r[]),  \
      (i, vr, n, c, r))                                                                                       \
    X(fmi3Status, fmi3EvaluateDiscreteStates, (fmi3Instance i), (i))                                        \
    X(fmi3Status, fmi3UpdateDiscreteStates,                                                                   \
      (fmi3Instance i, fmi3Boolean *need, fmi3Boolean *term, fmi3Boolean *nom, fmi3Boolean *val,              \
       fmi3Boolean *nextDef, fmi3Float64 *next),                                                              \
      (i, need, term, nom, val, nextDef, next))                                                               \
    X(fmi3Status, fmi3EnterContinuousTimeMode, (fmi3Instance i), (i))                                       \
    X(fmi3Status, fmi3CompletedIntegratorStep,                                                                \
      (fmi3Instance i, fmi3Boolean noSet, fmi3Boolean *enter, fmi3Boolean *term), (i, noSet, enter, term))    \
    X(fmi3Status, fmi3SetTime, (fmi3Instance i, fmi3Float64 t), (i, t))                                     \
    X(fmi3Status, fmi3SetContinuousStates, (fmi3Instance i, const fmi3Float64 x[], size_t n), (i, x, n))    \
    X(fmi3Status, fmi3GetContinuousStateDerivatives, (fmi3Instance i, fmi3Float64 d[], size_t n), (i, d, n)) \
    X(fmi3Status, fmi3GetEventIndicators, (fmi3Instance i, fmi3Float64 e[], size_t n), (i, e, n))           \
    X(fmi3Status, fmi3GetContinuousStates, (fmi3Instance i, fmi3Float64 x[], size_t n), (i, x, n))          \
    X(fmi3Status, fmi3GetNominalsOfContinuousStates, (fmi3Instance i, fmi3Float64 x[], size_t n), (i, x, n)) \
    X(fmi3Status, fmi3GetNumberOfEventIndicators, (fmi3Instance i, size_t *n), (i, n))                      \
    X(fmi3Status, fmi3GetNumberOfContinuousStates, (fmi3Instance i, size_t *n), (i, n))                     \
    X(fmi3Status, fmi3EnterStepMode, (fmi3Instance i), (i))                                                 \
    X(fmi3Status, fmi3GetOutputDerivatives,                                                                   \
      (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 o[], fmi3Float64 v[],       \
       size_t n),                                                                                             \
      (i, vr, nvr, o, v, n))                                                                                  \
    X(fmi3Status, fmi3DoStep,                                                                                 \
      (fmi3Instance i, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet, fmi3Boolean *event,                   \
       fmi3Boolean *term, fmi3Boolean *early, fmi3Float64 *last),                                             \
      (i, t, h, noSet, event, term, early, last))                                                             \
    X(fmi3Status, fmi3ActivateModelPartition, (fmi3Instance i, fmi3ValueReference clock, fmi3Float64 t),     \
      (i, clock, t))

FMI3_STATUS_FUNCTIONS(DECLARE)
static fmi3InstantiateModelExchangeTYPE *p_fmi3InstantiateModelExchange = NULL;
static fmi3InstantiateCoSimulationTYPE *p_fmi3InstantiateCoSimulation = NULL;
static fmi3InstantiateScheduledExecutionTYPE *p_fmi3InstantiateScheduledExecution = NULL;
static fmi3FreeInstanceTYPE *p_fmi3FreeInstance = NULL;

static void resolve_all(void) {
    RESOLVE(x, fmi3InstantiateModelExchange, x, x)
    RESOLVE(x, fmi3InstantiateCoSimulation, x, x)
    RESOLVE(x, fmi3InstantiateScheduledExecution, x, x)
    RESOLVE(x, fmi3FreeInstance, x, x)
    FMI3_STATUS_FUNCTIONS(RESOLVE)
}

FMI3_STATUS_FUNCTIONS(FORWARD)

const char *fmi3GetVersion(void) { return fmi3Version; }

/* Load pythonfmu's library if needed; 1 when its `name` can be called, else a report through the host's logger. */
static int ready_for(const char *name, fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    int ok;
    lock_take();
    ok = ensure_inner();
    if (ok && !lib_sym(inner, name)) {
        fail("auvbf loader: %s has no %s", AUVBF_INNER_NAME, name);
        ok = 0;
    }
    if (!ok) {
        if (log) log(env, fmi3Error, "logStatusError", message);
        else fprintf(stderr, "%s\n", message);
    }
    lock_give();
    return ok;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    if (!ready_for("fmi3InstantiateModelExchange", instanceEnvironment, logMessage)) return NULL;
    return p_fmi3InstantiateModelExchange(instanceName, instantiationToken, resourcePath, visible, loggingOn,
                                          instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    if (!ready_for("fmi3InstantiateCoSimulation", instanceEnvironment, logMessage)) return NULL;
    return p_fmi3InstantiateCoSimulation(instanceName, instantiationToken, resourcePath, visible, loggingOn,
                                         eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables,
                                         nRequiredIntermediateVariables, instanceEnvironment, logMessage,
                                         intermediateUpdate);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    if (!ready_for("fmi3InstantiateScheduledExecution", instanceEnvironment, logMessage)) return NULL;
    return p_fmi3InstantiateScheduledExecution(instanceName, instantiationToken, resourcePath, visible, loggingOn,
                                               instanceEnvironment, logMessage, clockUpdate, lockPreemption,
                                               unlockPreemption);
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (p_fmi3FreeInstance) p_fmi3FreeInstance(instance);
    else missing("fmi3FreeInstance");
}
#endif /* AUVBF_FMI */
