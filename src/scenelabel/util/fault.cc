#include "scenelabel/util/fault.h"

#include <signal.h>

#include <cstdlib>
#include <cstring>

namespace scenelabel {

void KillPoint(const char* step) {
  const char* at = std::getenv("SCENELABEL_KILL_AT");
  if (at != nullptr && std::strcmp(at, step) == 0) ::raise(SIGKILL);
}

}  // namespace scenelabel
