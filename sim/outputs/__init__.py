"""What a run leaves besides its metrics: video frames, the video file and the plots."""
