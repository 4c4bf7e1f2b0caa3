"""Studies that reproduce and extend the paper's numerical results."""
