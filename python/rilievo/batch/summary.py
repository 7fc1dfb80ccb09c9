"""The end of a run: summary.json and summary.csv (one row per model) and the contact sheet of
the front previews, failed models first, so a person finds the bad ones at a glance."""
import csv
import io
import json
import math
import os
import tempfile

COLUMNS = ("model", "status", "reason", "vertices", "faces", "parts", "handles", "mna_deg", "normal_psnr_db",
           "depth_ratio", "seconds")
# A page of the sheet: more tiles than this would make a picture no viewer shows whole.
TILES_PER_PAGE = 100
TILE_WIDTH, PICTURE_HEIGHT, CAPTION_HEIGHT = 240, 200, 44


def row(model, status, report=None, reason="", **extra):
    """One model's line of the summary: its figures from the report when there is one; `extra`
    goes to summary.json only."""
    line = dict.fromkeys(COLUMNS, None)
    line.update(model=model, status=status, reason=reason, **extra)
    if report is not None:
        quality = report.get("quality", {})
        line.update(vertices=report["input"]["vertices"], faces=report["input"]["faces"],
                    parts=report["parts"]["total"],
                    handles=sum(len(ids) for ids in report["handles"].values()),
                    mna_deg=quality.get("mna_deg"), normal_psnr_db=quality.get("normal_psnr_db"),
                    depth_ratio=quality.get("depth_ratio"), seconds=report["seconds"]["total"])
    return line


def _write_atomic(path, data):
    folder = os.path.dirname(path)
    descriptor, temporary = tempfile.mkstemp(dir=folder, prefix=".summary-")
    try:
        with os.fdopen(descriptor, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


def write_tables(target, rows, totals):
    """summary.json (the totals and every row) and summary.csv (the rows) in `target`, atomically."""
    _write_atomic(os.path.join(target, "summary.json"),
                  (json.dumps({**totals, "models": rows}, indent=2) + "\n").encode())
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    _write_atomic(os.path.join(target, "summary.csv"), text.getvalue().encode())


def _figures(line):
    if line["status"] == "failed":
        return "failed"
    if line["mna_deg"] is None:  # a report without the quality measures
        return line["status"]
    return f"{line['status']}  mNA {line['mna_deg']:.1f}°  PSNR {line['normal_psnr_db']:.1f} dB"


def _wrapped(draw, text, font, width, lines):
    """`text` broken into at most `lines` lines no wider than `width`."""
    out, current = [], ""
    for word in text.split():
        trial = f"{current} {word}".strip()
        if draw.textlength(trial, font=font) <= width or not current:
            current = trial
        else:
            out.append(current)
            current = word
    out.append(current)
    if len(out) > lines:
        out = out[:lines]
        out[-1] += " …"
    return out


def write_contact_sheets(target, rows, front_picture):
    """contact_sheet.png in `target` (contact_sheet_2.png, … past TILES_PER_PAGE models): each
    model's front preview (model left, relief right) captioned with its name and figures, a
    failed one as its reason on red. `front_picture(model)` is the preview's path. The paths written."""
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default(size=13)
    ordered = sorted(rows, key=lambda line: (line["status"] != "failed", line["model"]))
    written = []
    for page in range(math.ceil(len(ordered) / TILES_PER_PAGE)):
        tiles = ordered[page * TILES_PER_PAGE:(page + 1) * TILES_PER_PAGE]
        columns = min(len(tiles), 8)
        tile_height = PICTURE_HEIGHT + CAPTION_HEIGHT
        sheet = Image.new("RGB", (columns * TILE_WIDTH, math.ceil(len(tiles) / columns) * tile_height), "white")
        draw = ImageDraw.Draw(sheet)
        for index, line in enumerate(tiles):
            x, y = index % columns * TILE_WIDTH, index // columns * tile_height
            if line["status"] == "failed":
                draw.rectangle([x + 4, y + 4, x + TILE_WIDTH - 5, y + PICTURE_HEIGHT - 5], fill=(200, 40, 40))
                for number, text in enumerate(_wrapped(draw, line["reason"], font, TILE_WIDTH - 20, 10)):
                    draw.text((x + 10, y + 10 + 17 * number), text, fill="white", font=font)
            else:
                with Image.open(front_picture(line["model"])) as picture:
                    picture = picture.convert("RGB")
                    picture.thumbnail((TILE_WIDTH - 8, PICTURE_HEIGHT - 8))
                    sheet.paste(picture, (x + (TILE_WIDTH - picture.width) // 2,
                                          y + (PICTURE_HEIGHT - picture.height) // 2))
            name = _wrapped(draw, line["model"], font, TILE_WIDTH - 8, 1)[0]
            draw.text((x + 4, y + PICTURE_HEIGHT), name, fill="black", font=font)
            draw.text((x + 4, y + PICTURE_HEIGHT + 18), _figures(line),
                      fill=(200, 40, 40) if line["status"] == "failed" else (60, 60, 60), font=font)
        name = "contact_sheet.png" if page == 0 else f"contact_sheet_{page + 1}.png"
        buffer = io.BytesIO()
        sheet.save(buffer, "PNG")
        _write_atomic(os.path.join(target, name), buffer.getvalue())
        written.append(os.path.join(target, name))
    return written
