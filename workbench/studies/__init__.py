"""Studies: small experiments that produce a figure and a table (depth precision, ...)."""
