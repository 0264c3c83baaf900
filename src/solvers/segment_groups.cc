#include "solvers/segment_groups.h"

#include <algorithm>
#include <string>

#include "shellspace/types.h"

namespace shellspace {
namespace internal {

SegmentGroups::SegmentGroups(const ShapeGraph& graph, const std::vector<int>& segment_group,
                             const std::vector<int>& block_offset, const SparsePattern& pattern, int m,
                             ProcessGroup processes)
    : processes_(std::move(processes)),
      rank_(processes_.all_gather ? processes_.rank : 0),
      size_(processes_.all_gather ? processes_.size : 1),
      block_size_(3 * m),
      block_offset_(block_offset) {
  const std::vector<ShapeSegment>& segments = graph.segments();
  if (segment_group.size() != segments.size() || segments.empty() || segment_group.front() != 0)
    throw Error("segment groups: one group per segment, the first 0");
  segment_begin_.push_back(0);
  for (std::size_t k = 1; k < segments.size(); ++k) {
    const int step = segment_group[k] - segment_group[k - 1];
    if (step < 0 || step > 1) throw Error("segment groups: the groups must run 0, 1, ... in segment order");
    if (step == 1) segment_begin_.push_back(static_cast<int>(k));
  }
  segment_begin_.push_back(static_cast<int>(segments.size()));
  const int groups = num_groups(), blocks = graph.num_blocks();
  // A block's group: the one group whose segments touch it, or -1 where several do.
  constexpr int kUntouched = -2;
  std::vector<int> block_group(blocks, kUntouched);
  for (std::size_t k = 0; k < segments.size(); ++k)
    for (int shape : {segments[k].undeformed, segments[k].deformed}) {
      const int b = graph.block(shape);
      if (b < 0) continue;
      int& g = block_group[b];
      g = g == kUntouched || g == segment_group[k] ? segment_group[k] : -1;
    }
  group_blocks_.resize(groups);
  for (int b = 0; b < blocks; ++b) {
    block_owner_.push_back((block_group[b] >= 0 ? block_group[b] : groups) % size_);
    (block_group[b] >= 0 ? group_blocks_[block_group[b]] : shared_blocks_).push_back(b);
  }
  // A Hessian entry belongs to its blocks' group; one between a shared block and a
  // group's block to that group (the segment that joins them is the group's).
  std::vector<int> unknown_block(block_offset.back());
  for (int b = 0; b < blocks; ++b)
    std::fill(unknown_block.begin() + block_offset[b], unknown_block.begin() + block_offset[b + 1], b);
  group_entries_.resize(groups);
  for (int j = 0; j < pattern.size; ++j)
    for (int k = pattern.outer[j]; k < pattern.outer[j + 1]; ++k) {
      const int a = block_group[unknown_block[pattern.inner[k]]], c = block_group[unknown_block[j]];
      if (a >= 0 && c >= 0 && a != c) throw Error("segment groups: a Hessian entry joins two groups");
      const int g = a >= 0 ? a : c;
      (g >= 0 ? group_entries_[g] : shared_entries_).push_back(k);
    }
}

bool SegmentGroups::Evaluates(int g) const { return g % size_ == rank_; }

void SegmentGroups::Pack(int g, double energy, bool finite, const Output& out, std::vector<double>* buffer) const {
  buffer->push_back(energy);
  buffer->push_back(finite ? 1.0 : 0.0);
  auto append_blocks = [&](const std::vector<int>& blocks, double* full, bool zero) {
    for (int b : blocks) {
      double* begin = full + static_cast<std::ptrdiff_t>(b) * block_size_;
      buffer->insert(buffer->end(), begin, begin + block_size_);
      if (zero) std::fill(begin, begin + block_size_, 0.0);
    }
  };
  if (size_ > 1) {  // the other processes' copy of this group's own entries
    if (out.values)
      for (int k : group_entries_[g]) buffer->push_back(out.values[k]);
    append_blocks(group_blocks_[g], out.gradient, false);
    append_blocks(group_blocks_[g], out.magnitude, false);
  }
  if (out.values)
    for (int k : shared_entries_) buffer->push_back(out.values[k]), out.values[k] = 0.0;
  append_blocks(shared_blocks_, out.gradient, true);
  append_blocks(shared_blocks_, out.magnitude, true);
}

double SegmentGroups::Unpack(const std::vector<double>& buffer, const Output& out, bool* finite) const {
  const std::vector<std::vector<double>> all = processes_.AllGather(buffer);
  // Each process' buffer holds its groups in ascending order: find where each begins.
  const int groups = num_groups();
  std::vector<const double*> at(groups);
  std::vector<std::size_t> position(size_, 0);
  const std::size_t shared_values = out.values ? shared_entries_.size() : 0;
  for (int g = 0; g < groups; ++g) {
    const int r = g % size_;
    at[g] = all[r].data() + position[r];
    std::size_t length = 2 + shared_values + 2 * shared_blocks_.size() * block_size_;
    if (size_ > 1) length += (out.values ? group_entries_[g].size() : 0) + 2 * group_blocks_[g].size() * block_size_;
    position[r] += length;
    if (position[r] > all[r].size()) throw Error("segment groups: a process sent a short buffer");
  }
  double energy = 0.0;
  *finite = true;
  for (int b : shared_blocks_) {
    std::fill_n(out.gradient + static_cast<std::ptrdiff_t>(b) * block_size_, block_size_, 0.0);
    std::fill_n(out.magnitude + static_cast<std::ptrdiff_t>(b) * block_size_, block_size_, 0.0);
  }
  for (int g = 0; g < groups; ++g) {
    const double* p = at[g];
    energy += p[0];
    *finite = *finite && p[1] != 0.0;
    p += 2;
    const bool copy = size_ > 1 && g % size_ != rank_;
    if (size_ > 1) {
      if (out.values)
        for (int k : group_entries_[g]) {
          if (copy) out.values[k] = *p;
          ++p;
        }
      for (double* full : {out.gradient, out.magnitude})
        for (int b : group_blocks_[g]) {
          if (copy) std::copy_n(p, block_size_, full + static_cast<std::ptrdiff_t>(b) * block_size_);
          p += block_size_;
        }
    }
    if (out.values)
      for (int k : shared_entries_) out.values[k] += *p++;
    for (double* full : {out.gradient, out.magnitude})
      for (int b : shared_blocks_) {
        double* target = full + static_cast<std::ptrdiff_t>(b) * block_size_;
        for (int i = 0; i < block_size_; ++i) target[i] += p[i];
        p += block_size_;
      }
  }
  return energy;
}

double SegmentGroups::SumEnergies(const std::vector<double>& mine) const {
  const std::vector<std::vector<double>> all = processes_.AllGather(mine);
  double energy = 0.0;
  for (int g = 0; g < num_groups(); ++g) energy += all[g % size_].at(g / size_);
  return energy;
}

void SegmentGroups::ShareBlocks(double* z) const {
  if (size_ == 1) return;
  std::vector<double> own;
  for (int b = 0; b < num_blocks(); ++b)
    if (Owns(b)) own.insert(own.end(), z + block_offset_[b], z + block_offset_[b + 1]);
  const std::vector<std::vector<double>> all = processes_.AllGather(own);
  std::vector<std::size_t> position(size_, 0);
  for (int b = 0; b < num_blocks(); ++b) {
    const int r = block_owner_[b];
    const int length = block_offset_[b + 1] - block_offset_[b];
    if (r != rank_) std::copy_n(all[r].data() + position[r], length, z + block_offset_[b]);
    position[r] += length;
  }
}

std::vector<double> SegmentGroups::GatherBlockValues(const std::vector<double>& own) const {
  const std::vector<std::vector<double>> all = processes_.AllGather(own);
  std::vector<double> values(num_blocks());
  std::vector<std::size_t> position(size_, 0);
  for (int b = 0; b < num_blocks(); ++b) values[b] = all[block_owner_[b]].at(position[block_owner_[b]]++);
  return values;
}

}  // namespace internal
}  // namespace shellspace
