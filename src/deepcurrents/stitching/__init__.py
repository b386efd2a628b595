"""Stitched currents (the paper's §6 future work): part surfaces that share their boundary loops,
joined along those seams into one surface.

- `seams.find_seams`: which loop of which part is which loop of another part (shared source vertices), with the
  vertex correspondence and the check that the two parts run along it in opposite directions;
- `weld.weld_parts`: each part mesh's border zipped onto its seams' shared polylines, so that adjacent parts
  share the polyline's vertices and the assembled mesh has no gap and no crack along a seam;
- `assembly.assemble_body`: part runs of one body cleaned, taken to the body's frame, welded and measured;
- `outputs`: an assembled body written (body.ply, body.png, report.json) and summarised;
- `edit`: one seam edited in the body's frame and handed to both its parts (loops and harmonically deformed
  targets); `body_edit`: the edit applied to a body's part runs (refit) or part shape spaces (decoded);
- `space`: bodies decoded from part shape spaces at their own, edited or blended seams; `body_blend`: a strip of
  bodies blended between two.
"""
