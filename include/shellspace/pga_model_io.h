// shellspace/pga_model_io.h
//
// The saved statistical shape model (pga.h's PgaModel): a folder DIR with
//   DIR/mean.ply    the mean and the faces (binary PLY, IEEE doubles),
//   DIR/modes.bin   the r modes: the 8 bytes "SSPGAMD1", then r and m as little-endian
//                   64-bit integers, then r x m x 3 little-endian IEEE doubles (mode by
//                   mode, vertex-major like Positions' data),
//   DIR/model.json  format, version, vertex and mode counts, K, material, weights,
//                   variances (shortest round-trip decimals), fixed vertex indices, and
//                   the explained fractions for readers (recomputed on loading).
// Every file is written atomically, model.json last, so a folder holds a model only
// once every file of it is complete. LoadModel returns the saved model bit for bit.
#ifndef SHELLSPACE_PGA_MODEL_IO_H_
#define SHELLSPACE_PGA_MODEL_IO_H_

#include <string>

#include "shellspace/pga.h"

namespace shellspace {

// Writes `model` into `folder` (created if missing). Throws shellspace::Error naming the
// file for an inconsistent model or a failed write.
void SaveModel(const std::string& folder, const PgaModel& model);

// Reads the model in `folder`. Throws a one-line shellspace::Error naming the file for
// a missing folder or file, a format or version it does not know, and contents that
// are malformed or disagree with each other (counts, sizes, non-finite values).
PgaModel LoadModel(const std::string& folder);

}  // namespace shellspace

#endif  // SHELLSPACE_PGA_MODEL_IO_H_
