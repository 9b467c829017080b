// Fault injection for the kill tests. A writer of user data marks the steps where a crash would
// matter; when the environment variable SCENELABEL_KILL_AT names one of them, the process raises
// SIGKILL on itself there, exactly as a user's kill -9 or a power cut would stop it. Unset (the
// normal case) it costs one getenv per step. Steps:
//   atomic-write.temp-written     the temporary file is complete and fsynced, not yet renamed
//   atomic-write.backup-kept      <file>.bak points at the previous version, the file not replaced
//   atomic-write.renamed          the new file is in place, the folder not yet fsynced
//   staged-dir.before-commit      the staged folder is complete, the target untouched
//   staged-dir.exchanged          the target is the new folder, the old one under the staging name
//   label.frame-written           the first frame's label files are in the staging folder
//   integrate.fused               poses and fusion done, nothing of scene/ written yet
#pragma once

namespace scenelabel {

// Raises SIGKILL when SCENELABEL_KILL_AT equals `step`.
void KillPoint(const char* step);

}  // namespace scenelabel
