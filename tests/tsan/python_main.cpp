// Python's own main, in an executable built with ThreadSanitizer: its runtime linked in and
// started before anything else, which preloading it into /usr/bin/python3 cannot do (libstdc++'s
// start-up calls an interceptor before the runtime is ready). scripts/tsan.sh runs
// python_worker.py with it.
#include <Python.h>

int main(int argc, char** argv) { return Py_BytesMain(argc, argv); }
