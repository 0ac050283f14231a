// A command's output folder, written as a whole: the files go into a new
// temporary folder beside it, which then takes the folder's place in one
// rename. A reader (or a second run) sees the previous complete result or
// the new complete one, never a mix, and a run that fails or is stopped
// midway leaves the previous result as it was and no temporary files.
//
//   OutputFolder folder(out);          // checks `out`, creates the temporary
//   write(folder.path() / "a.json");   // ... every file of the result
//   folder.commit();                   // the result replaces `out`
//
// Without commit() (an exception while writing) the destructor removes the
// temporary folder. While an OutputFolder lives, SIGINT, SIGTERM and
// SIGHUP are held back (a handler notes them; the destructor delivers them
// to the previous handlers), so an interrupt during the writing takes effect
// after the result is in place or the temporary folder is gone, never in
// between; a run killed outright (SIGKILL, power loss) can leave a
// temporary folder, which the next run into the same folder removes.
//
// Two runs into one folder at once each write their own temporary folder;
// the last to commit wins, whole. The swap is renameat2(RENAME_EXCHANGE);
// on a file system without it the old folder is renamed away first, so for
// a moment the folder is absent (still never mixed).
#pragma once

#include <filesystem>

namespace penumbra {

class OutputFolder {
 public:
  // Throws InputError (naming `out`) if `out` exists and is neither a
  // folder this program wrote (one holding `marker`) nor an empty folder:
  // the whole folder is replaced, so it must not hold anything else.
  OutputFolder(const std::filesystem::path& out, const char* marker);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  // Where to write the files.
  const std::filesystem::path& path() const { return temporary; }
  // Puts the written folder in the place of `out` and removes the old one.
  // Throws std::runtime_error if the rename fails (the old result stays).
  void commit();

 private:
  std::filesystem::path target, temporary;
  bool committed = false;
};

}  // namespace penumbra
