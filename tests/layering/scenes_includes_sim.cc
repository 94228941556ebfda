// Compiled with the include path of scenes/ (armbench::scenes) by the ctest
// layering.upward_include_does_not_compile, which passes only when the compiler cannot find the
// second header: a file of scenes/ cannot include sim/, a layer above it.
#include "scenes/plant.h"    // scenes/' own headers resolve
#include "sim/simulation.h"  // a higher layer's do not
