# packaging: filled below
