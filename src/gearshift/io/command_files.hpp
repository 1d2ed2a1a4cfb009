// The files one command reads and writes, checked together before it does any
// work, so that no output ever lands on an input and nothing a user made is
// replaced without asking:
//   - an output that is one of the inputs (or whose PATH.partial is) is
//     refused always, even with --force;
//   - two outputs that are the same file are refused;
//   - an output that is not a regular file (a directory, a FIFO, a device
//     such as /dev/null) is refused: writing PATH.partial and renaming it
//     would replace the node itself;
//   - an output that exists is refused unless the command has --force.
// Files are compared as files: by device and inode when both exist (so a
// hard link, a symbolic link, "./x" and "x" are all the same file), else by
// their weakly canonical paths. Every refusal is an InputError naming the
// option that gave the output.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace gearshift::io {

class CommandFiles {
 public:
  // `force_option` is how the refusals tell the user to replace a file:
  // the CLI's "--force", the Python bindings' "force=True".
  explicit CommandFiles(std::string force_option = "--force")
      : force_option_(std::move(force_option)) {}

  // A file the command reads.
  void input(const std::string& path);
  // An input given as a built-in name or a path (device presets, gearbox
  // profiles and models): a file only when the loaders read it as one
  // (it contains '/' or ends in ".toml"); a built-in name is no file.
  void named_input(const std::string& name_or_path);

  // A file the command writes (through PATH.partial and a rename); empty is
  // none. `option` names it in the errors ("-o", "--log").
  void output_file(const std::string& path, const std::string& option);
  // A directory the command writes its own files into (`report -o DIR`): it
  // may be absent or empty; one that holds anything needs --force, and then
  // only the files the command writes are replaced. `own_files` are those
  // files' names, exactly or as "*.ext"; an input among them is refused.
  void output_directory(const std::string& path, const std::string& option,
                        std::vector<std::string> own_files);

  // Throws InputError(option, ...) for the first output that breaks a rule
  // above, in the order they were given.
  void check(bool force) const;

 private:
  struct Output {
    std::string path;
    std::string option;
    bool directory{false};
    std::vector<std::string> own_files;
  };
  void check_parent_can_be_made(const Output& output) const;
  void check_file(const Output& output, std::size_t index, bool force) const;
  void check_directory(const Output& output, bool force) const;
  void refuse_if_input(const std::string& path, const Output& output) const;

  std::string force_option_;
  std::vector<std::string> inputs_;
  std::vector<Output> outputs_;
};

}  // namespace gearshift::io
