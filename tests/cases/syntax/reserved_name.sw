// Statement keywords cannot be names.
const sampling = 0.5
