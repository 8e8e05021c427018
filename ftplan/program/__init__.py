"""The test program: sorties flown one after another, each starting from every sample flown
before it, until the model meets its spec (folder, matrix, fly, progress, figures, campaign)."""
