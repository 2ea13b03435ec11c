/* A shared library without the plugin entry, compiled as C: plugin.h is plain C, and the loader
   names the missing symbol. */
#include "armkit/ik/plugin.h"

int armkit_ik_plugin_not_the_entry(void) { return ARMKIT_IK_PLUGIN_ABI_VERSION; }
