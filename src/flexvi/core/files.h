// File helpers: atomic writes, reading whole files, and expanding an image-set
// specification (glob, list file or folder) into a sorted list of paths.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace flexvi {

// Writes `contents` to `path` atomically: into a temporary file beside it, then
// renamed over it, so that an error or Ctrl-C never leaves a half-written file. A single
// OutputSet (output_set.h): links, FIFOs and devices are refused, not replaced.
void WriteFileAtomically(const std::string& path, const std::string& contents);

// Reads a whole file; throws flexvi::Error when it cannot be read.
std::string ReadFile(const std::string& path);

bool FileExists(const std::string& path);

// Throws flexvi::Error unless `path` can be written (its folder exists, it is absent or a
// regular file): checked before long work, so that a typo in an output path does not cost
// a whole run. The same check as OutputSet::AddFile.
void RequireWritableOutput(const std::string& path);

// Expands an image-set specification into sorted, existing file paths:
//  - a folder: every *.png, *.jpg, *.jpeg, *.bmp, *.tif(f), *.pgm in it;
//  - a list file (ending in .txt or .lst): one path a line, relative to the file;
//  - otherwise a shell glob ("images/left_*.png").
// Throws flexvi::Error when nothing matches, a listed file is missing, an image-named
// folder entry cannot be opened (a symbolic link loop) or a name is not valid UTF-8.
std::vector<std::string> ExpandImageSet(const std::string& spec);

// Throws flexvi::Error when two of `paths` name one file (after resolving links and
// "..") or two files with identical contents (by hash, confirmed byte by byte): the same
// view counted twice would weigh double, and detecting 5,000 copies costs 5,000 times.
void RequireDistinctImages(const std::vector<std::string>& paths);
// Throws flexvi::Error unless `path` is valid UTF-8.
void RequireUtf8FileName(const std::string& path);

// A pairs list: one "left,right" line per pair ('#' comments, blanks around names
// allowed). Throws flexvi::Error naming the line for anything else, and for a list that
// names no pairs. Files are not checked here.
std::vector<std::pair<std::string, std::string>> ParsePairsList(const std::string& text,
                                                                const std::string& source);

// Pairs left and right images by the last number in their file names (cam1_014.jpg with
// cam2_014.jpg), in increasing number. Files without a partner (or without a number) go
// to `unmatched`. Throws flexvi::Error when a number appears twice in one set.
std::vector<std::pair<std::string, std::string>> PairImagesByNumber(
    const std::vector<std::string>& left, const std::vector<std::string>& right,
    std::vector<std::string>* unmatched);

// 64-bit FNV-1a hash, used to key caches by content (not cryptographic).
uint64_t Fnv1a64(const void* data, size_t size, uint64_t seed = 1469598103934665603ULL);
std::string HexString(uint64_t value);

}  // namespace flexvi
