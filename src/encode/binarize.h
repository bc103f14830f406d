/* binarize.h — the code rotations of docs/algorithms.md §2.2 (internal; training: train/binarize_train.h). Every binariser reduces to a
 * matrix R applied to the first d' PCA coordinates, bit i = [ (z[:d'] · R)_i ≥ 0 ]:
 *   ITQ       d' = b, R b × b orthogonal, trained (Gong & Lazebnik)
 *   SRP       d' = d, R d × b with i.i.d. N(0, 1) entries
 *   PCA-RR    d' = b, R b × b Haar-random orthogonal
 *   PCA-sign  d' = b, R = I_b
 * Matrices are row-major doubles. */
#ifndef PCANBNN_BINARIZE_H
#define PCANBNN_BINARIZE_H

#include <stddef.h>
#include <stdint.h>

#include "pcanbnn/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Iterations of ITQ (the number used by Gong & Lazebnik). */
#define ENC_ITQ_ITERS 50

/* Rows of R a binariser needs (b or d), or 0 when b and d do not fit the binariser. */
size_t enc_binarizer_rows(pcanbnn_binarizer_t kind, size_t d, unsigned b);

#ifdef __cplusplus
}
#endif

#endif
