#include "hydrofiber/common.h"
#include "hydrofiber/version.h"

const char *hf_version_string(void) { return HF_VERSION_STRING; }

void hf_version(int *major, int *minor, int *patch) {
  if (major) *major = HF_VERSION_MAJOR;
  if (minor) *minor = HF_VERSION_MINOR;
  if (patch) *patch = HF_VERSION_PATCH;
}
