"""Launch-free experiment orchestration for coop: process supervision, MCAP recording and replay, metrics, figures; and the ros2-run stand-in."""
