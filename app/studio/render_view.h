#pragma once
// A view of the scene layer in the studio: the panels are drawn by widgets::Renderer into an
// image (Mesa, the same pixels as `hmr render`) and shown by Qt; no OpenGL context of Qt's is
// used (Qt's offscreen and Xvfb platforms give none that Debian's VTK accepts).
//
// Mouse: left drag orbits every panel together (the linked front and side views stay 90 degrees
// apart), the wheel zooms, a click reports the pixel; `grab` lets the owner take a press (a
// joint under the cursor) and then receives the drag.
#include <QImage>
#include <QWidget>
#include <functional>
#include <memory>
#include <vector>

#include "hmr/widgets/renderer.h"

namespace hmr::studio {

class RenderView : public QWidget {
  Q_OBJECT

 public:
  explicit RenderView(QWidget* parent = nullptr);
  ~RenderView() override;

  void setScene(const widgets::SceneData* scene);      // not owned; nullptr: blank
  void setPanels(std::vector<widgets::Panel> panels);  // keeps the current orbit and zoom
  std::vector<widgets::Panel>& panels() { return panels_; }
  void resetCamera();
  void refresh();  // re-render at the next paint (scene data changed)
  // The last rendered image (renders first when out of date).
  QImage image();
  const widgets::Renderer* renderer() const { return renderer_.get(); }
  double lastRenderMs() const { return render_ms_; }

  // Called on a left press: return true to take the drag (then onDrag/onRelease get it).
  std::function<bool(int panel, QPointF pixel)> grab;
  std::function<void(int panel, QPointF pixel)> onDrag;
  std::function<void()> onRelease;
  // The mouse moved over the view with no button down (set: the view tracks the mouse).
  std::function<void(int panel, QPointF pixel)> onHover;

 signals:
  void clicked(int panel, QPointF pixel, Qt::KeyboardModifiers modifiers);
  void rightClicked(int panel, QPointF pixel);
  void rendered();

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;
  QSize sizeHint() const override { return {640, 480}; }

 private:
  void renderNow();

  const widgets::SceneData* scene_ = nullptr;
  std::vector<widgets::Panel> panels_;
  std::unique_ptr<widgets::Renderer> renderer_;
  QImage image_;
  bool dirty_ = true;
  double render_ms_ = 0;
  enum class Drag { kNone, kOrbit, kOwner } drag_ = Drag::kNone;
  QPointF press_, last_;
  int press_panel_ = -1;
  bool moved_ = false;
};

}  // namespace hmr::studio
