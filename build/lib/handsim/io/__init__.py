"""What writes and shows: recordings, rendering, viewers, output directories, progress."""
