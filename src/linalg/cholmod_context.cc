#include "linalg/cholmod_context.h"

namespace shellspace {
namespace internal {

CholmodContext::CholmodContext() {
  cholmod_start(&common_);
  common_.print = 0;
  common_.error_handler = nullptr;
}

CholmodContext::~CholmodContext() { cholmod_finish(&common_); }

}  // namespace internal
}  // namespace shellspace
