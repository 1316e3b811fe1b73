#include "render_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <chrono>
#include <cmath>

#include "hmr/core/log.h"

namespace hmr::studio {

RenderView::RenderView(QWidget* parent) : QWidget(parent) {
  setMouseTracking(false);
  setMinimumSize(160, 120);
  setFocusPolicy(Qt::ClickFocus);
}

RenderView::~RenderView() = default;

void RenderView::setScene(const widgets::SceneData* scene) {
  scene_ = scene;
  refresh();
}

void RenderView::setPanels(std::vector<widgets::Panel> panels) {
  if (!panels_.empty()) {
    for (std::size_t i = 0; i < panels.size(); ++i) {
      const widgets::Panel& old = panels_[std::min(i, panels_.size() - 1)];
      panels[i].orbit_deg = old.orbit_deg;
      panels[i].elevation_deg = old.elevation_deg;
      panels[i].zoom = old.zoom;
    }
  }
  panels_ = std::move(panels);
  refresh();
}

void RenderView::resetCamera() {
  for (widgets::Panel& p : panels_) {
    p.orbit_deg = p.elevation_deg = 0;
    p.zoom = 1;
  }
  refresh();
}

void RenderView::refresh() {
  dirty_ = true;
  update();
}

void RenderView::renderNow() {
  dirty_ = false;
  const int w = std::max(16, width()), h = std::max(16, height());
  if (scene_ == nullptr || panels_.empty()) {
    image_ = QImage(w, h, QImage::Format_RGB888);
    image_.fill(Qt::white);
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  try {
    if (!renderer_) {
      renderer_ = std::make_unique<widgets::Renderer>(w, h);
    } else if (image_.width() != w || image_.height() != h) {
      renderer_->resize(w, h);
    }
    renderer_->setPanels(*scene_, panels_);
    renderer_->render();
    const widgets::Image img = renderer_->capture();
    image_ =
        QImage(img.rgb.data(), img.width, img.height, img.width * 3, QImage::Format_RGB888).copy();
  } catch (const std::exception& e) {
    logger().error("studio view: {}", e.what());
    image_ = QImage(w, h, QImage::Format_RGB888);
    image_.fill(Qt::lightGray);
  }
  render_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  emit rendered();
}

QImage RenderView::image() {
  if (dirty_ || image_.isNull()) renderNow();
  return image_;
}

void RenderView::paintEvent(QPaintEvent*) {
  if (dirty_ || image_.isNull() || image_.width() != std::max(16, width()) ||
      image_.height() != std::max(16, height()))
    renderNow();
  QPainter painter(this);
  painter.drawImage(0, 0, image_);
}

void RenderView::mousePressEvent(QMouseEvent* e) {
  if (e->button() == Qt::RightButton && renderer_) {
    emit rightClicked(renderer_->panelAt({e->localPos().x(), e->localPos().y()}), e->localPos());
    return;
  }
  if (e->button() != Qt::LeftButton) return;
  press_ = last_ = e->localPos();
  moved_ = false;
  press_panel_ = renderer_ ? renderer_->panelAt({press_.x(), press_.y()}) : -1;
  drag_ = (grab && press_panel_ >= 0 && grab(press_panel_, press_)) ? Drag::kOwner : Drag::kOrbit;
}

void RenderView::mouseMoveEvent(QMouseEvent* e) {
  if (drag_ == Drag::kNone) {
    if (onHover && renderer_)
      onHover(renderer_->panelAt({e->localPos().x(), e->localPos().y()}), e->localPos());
    return;
  }
  const QPointF p = e->localPos();
  if ((p - press_).manhattanLength() > 3) moved_ = true;
  if (drag_ == Drag::kOwner) {
    if (onDrag) onDrag(press_panel_, p);
  } else if (moved_) {
    const QPointF d = p - last_;
    for (widgets::Panel& q : panels_) {
      q.orbit_deg -= 0.4 * d.x();
      q.elevation_deg = std::clamp(q.elevation_deg + 0.3 * d.y(), -80.0, 80.0);
    }
    refresh();
  }
  last_ = p;
}

void RenderView::mouseReleaseEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton || drag_ == Drag::kNone) return;
  const Drag was = drag_;
  drag_ = Drag::kNone;
  if (was == Drag::kOwner) {
    if (onRelease) onRelease();
    return;
  }
  if (!moved_) emit clicked(press_panel_, press_, e->modifiers());
}

void RenderView::wheelEvent(QWheelEvent* e) {
  const double f = std::pow(1.0015, e->angleDelta().y());
  for (widgets::Panel& q : panels_) q.zoom = std::clamp(q.zoom * f, 0.2, 20.0);
  refresh();
}

}  // namespace hmr::studio
