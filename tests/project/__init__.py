"""The project as a whole: contracts, layers, plugin recipes, docs as code, baselines."""
