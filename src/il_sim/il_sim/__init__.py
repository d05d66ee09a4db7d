import il_msgs_py  # noqa: F401  (first: it pins numpy's kernels before numpy loads)
