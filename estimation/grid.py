"""The belief grid over the map: cell <-> world conversion, feasibility mask, room masks."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from world.layout import Footprint, Layout


@dataclass(frozen=True, eq=False)
class Grid:
    """A regular grid: array index [row, col] is the cell whose centre is
    (xmin + (col + 0.5) * resolution, ymin + (row + 0.5) * resolution).

    `feasible[row, col]` is True where a robot centre may be: inside the bounds shrunk by
    `inflation` and outside every wall and landmark footprint grown by `inflation`.
    """

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]
    feasible: np.ndarray = field(repr=False)
    layout: Layout | None = field(default=None, repr=False)
    inflation: float = 0.0

    def __post_init__(self) -> None:
        mask = np.asarray(self.feasible, dtype=bool)
        if mask.shape != tuple(self.shape):
            raise ValueError(f"feasible mask {mask.shape} does not match grid shape {self.shape}")
        mask = mask.copy()
        mask.flags.writeable = False
        object.__setattr__(self, "feasible", mask)

    @classmethod
    def from_layout(
        cls,
        layout: Layout,
        resolution: float = 0.1,
        shape: tuple[int, int] | None = None,
        inflation: float | None = None,
    ) -> Grid:
        """The grid over a layout's bounds; by default the cells cover the bounds (rounded up)
        and obstacles are grown by the layout's robot radius."""
        xmin, xmax, ymin, ymax = layout.bounds
        if shape is None:
            shape = (
                int(np.ceil((ymax - ymin) / resolution - 1e-9)),
                int(np.ceil((xmax - xmin) / resolution - 1e-9)),
            )
        radius = layout.robot_radius if inflation is None else inflation
        grid = cls(origin=(xmin, ymin), resolution=resolution, shape=shape, feasible=np.ones(shape, bool))
        free = layout.is_clear(grid.centres(), margin=radius)
        return cls(
            origin=(xmin, ymin),
            resolution=resolution,
            shape=shape,
            feasible=free,
            layout=layout,
            inflation=radius,
        )

    @classmethod
    def for_layout(cls, layout: Layout) -> Grid:
        """The belief grid the scene names (MJCF numeric 'belief_grid'), else 0.1 m cells over the bounds."""
        if layout.grid_shape is not None and layout.grid_resolution is not None:
            return cls.from_layout(layout, resolution=layout.grid_resolution, shape=layout.grid_shape)
        return cls.from_layout(layout)

    @property
    def rows(self) -> int:
        return self.shape[0]

    @property
    def cols(self) -> int:
        return self.shape[1]

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1]

    def centres(self) -> np.ndarray:
        """World coordinates of every cell centre, shape (rows, cols, 2)."""
        return self._centres

    @cached_property
    def _centres(self) -> np.ndarray:
        cols = self.origin[0] + (np.arange(self.cols) + 0.5) * self.resolution
        rows = self.origin[1] + (np.arange(self.rows) + 0.5) * self.resolution
        xx, yy = np.meshgrid(cols, rows)
        out = np.stack([xx, yy], axis=-1)
        out.flags.writeable = False
        return out

    def cell_of(self, point: np.ndarray | tuple[float, float]) -> tuple[int, int] | np.ndarray:
        """(row, col) of the cell containing a world point; an (..., 2) int array for many points.
        Points outside the grid give indices outside [0, shape)."""
        p = np.asarray(point, dtype=float)
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((p[..., 1] - self.origin[1]) / self.resolution).astype(int)
        if p.ndim == 1:
            return int(row), int(col)
        return np.stack([row, col], axis=-1)

    def centre_of(self, row: int, col: int) -> tuple[float, float]:
        """World coordinates of a cell centre."""
        return (
            self.origin[0] + (col + 0.5) * self.resolution,
            self.origin[1] + (row + 0.5) * self.resolution,
        )

    def contains_cell(self, row: int, col: int) -> bool:
        return 0 <= row < self.rows and 0 <= col < self.cols

    def is_feasible(self, point: np.ndarray | tuple[float, float]) -> bool:
        """True where the cell containing a world point is feasible."""
        row, col = self.cell_of(np.asarray(point, dtype=float)[:2])  # type: ignore[misc]
        return self.contains_cell(row, col) and bool(self.feasible[row, col])

    def footprint_mask(self, footprint: Footprint, margin: float = 0.0) -> np.ndarray:
        """Cells whose centre lies in a footprint grown by `margin`."""
        return footprint.contains(self.centres(), margin=margin)

    def room_mask(self, room: str, feasible_only: bool = True) -> np.ndarray:
        """Cells of a room (by display name), feasible ones only unless asked otherwise."""
        if self.layout is None:
            raise ValueError("this grid was not built from a layout")
        mask = self.footprint_mask(self.layout.room(room).footprint)
        return mask & self.feasible if feasible_only else mask

    @cached_property
    def room_index(self) -> np.ndarray:
        """Per cell, the index into layout.rooms of the room containing its centre (-1: none)."""
        if self.layout is None:
            raise ValueError("this grid was not built from a layout")
        index = np.full(self.shape, -1, dtype=int)
        for i, room in enumerate(self.layout.rooms):
            index[(index < 0) & self.footprint_mask(room.footprint)] = i
        return index
