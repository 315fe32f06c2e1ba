"""Element definitions. Each returns element matrices for *all* elements at once, shape (n_el, n, n)."""
