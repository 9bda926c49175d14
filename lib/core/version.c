#include "hydrofiber/common.h"
#include "hydrofiber/version.h"

const char *hf_version_string(void) { return HF_VERSION_STRING; }

void hf_version(int *major, int *minor, int *patch) {
  if (major) *major = HF_VERSION_MAJOR;
  if (minor) *minor = HF_VERSION_MINOR;
  if (patch) *patch = HF_VERSION_PATCH;
}

int hf_version_check(int major, int minor, int patch) {
  if (major < 0 || minor < 0 || patch < 0) return HF_EINVAL;
  if (major != HF_VERSION_MAJOR) return HF_EVERSION;
  /* 0.x: the ABI is promised within a minor release only */
  if (major == 0 && minor != HF_VERSION_MINOR) return HF_EVERSION;
  if (minor != HF_VERSION_MINOR) return minor < HF_VERSION_MINOR ? HF_OK : HF_EVERSION;
  return patch <= HF_VERSION_PATCH ? HF_OK : HF_EVERSION;
}
