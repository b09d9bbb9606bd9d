"""SR4000 depth sensing: camera model and simulator, capture files, perception."""
